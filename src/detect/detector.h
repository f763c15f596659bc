// Detectors map a rectilinear frame to detections (class, score, box, mask), behind one
// interface (docs/FRAMING.md). Backends: the simulated `oracle` (oracle_detector.h), `import`
// (import_detector.h) and the real `centernet` (centernet_detector.h).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "db/readers.h"
#include "framing/frame_set.h"
#include "geometry/camera.h"
#include "util/image.h"
#include "util/rle.h"

namespace sg3d {

struct Detection {
  std::string cls;  // COCO class name
  double score = 0;
  double bbox_x = 0, bbox_y = 0, bbox_w = 0, bbox_h = 0;  // frame pixels
  std::optional<Rle> mask;                                // over the frame, Width() × Height()
};

// A panorama as registered (the scan's pose), as the database holds it.
using PanoramaInfo = db::PanoramaRow;

struct FrameInput {
  std::string frame_name;
  FrameSpec spec;
  const Image8* image = nullptr;  // the sampled frame; null when NeedsImage() is false
};

class Detector {
 public:
  virtual ~Detector() = default;
  // Stored in detection.detector.
  virtual std::string Name() const = 0;
  virtual bool NeedsImage() const = 0;
  // Called once per panorama, before its frames, with all of its frame specs.
  virtual void BeginPanorama(const PanoramaInfo& pano, const std::vector<FrameSpec>& specs) = 0;
  // Thread-safe between BeginPanorama calls; deterministic for the same inputs.
  virtual std::vector<Detection> Detect(const FrameInput& frame) const = 0;
  // What the stage's summary should add about this run (e.g. boxes dropped); "" for nothing.
  virtual std::string Summary() const { return ""; }
};

}  // namespace sg3d
