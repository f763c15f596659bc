// Stage 2, frame: the frame set of every panorama, and the frames of every posed pinhole
// image (the image itself, whole or in tiles), as `frame` rows. Frames are sampled in memory
// when a detector runs; `frame` rows name them and carry their parameters.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "db/readers.h"
#include "db/stage_scope.h"
#include "framing/frame_set.h"

namespace sg3d {

struct FrameOptions {
  std::string frame_set = "paper225";  // paper225, cube6 or yaw:pitch:fov[:size],...
  // A pinhole image's frames (framing/frame_set.h ImageTiles): "whole", or "tiles:S" where
  // the detector should see the image at its own resolution in S × S pieces.
  std::string image_frames = "whole";
  // Every k-th pinhole image (in id order, the capture's order) is framed; the others stay
  // cameras of the graph but no stage detects on or projects from them. A 30 Hz capture's
  // neighbouring frames see nearly the same pixels: every 10th keeps the coverage at a tenth
  // of the cost.
  int image_stride = 1;
  // At most this many pinhole images pass the stride: where more would (a 5 000-frame ScanNet
  // scan), the stride is raised to the smallest that lets at most this many through, and the
  // stage's summary says so. 0: no bound. 600 images build in minutes on 2 cores
  // (docs/BENCHMARKS.md) and see each object of a room-scale capture many times over.
  int max_images = 600;
  // Of those, an image is framed only when it adds to the coverage (framing/image_choice.h):
  // at least this share of the surface it sees well is seen well by fewer than
  // image_coverage_views framed images before it. 0: off, every candidate is framed.
  double image_coverage = 0;
  int image_coverage_views = 3;
  void Check() const;
  std::string ToJson() const;
  static FrameOptions FromJson(const std::string& text);  // ToJson's text back
};

struct FrameResult {
  int image_stride = 1;  // the stride used: options' or the one max_images raised it to
  size_t panoramas = 0;
  size_t images = 0;    // pinhole cameras framed
  size_t pinholes = 0;  // pinhole cameras
  size_t frames = 0;
};

// Which pinhole images the options frame, in words: "every 10th, by coverage (0.2 new, 3
// views)", "every one"; with the stride the stage used where max_images raised it ("every 9th,
// raised from 1 by --max-images 600").
std::string ImageChoiceText(const FrameOptions& options, int used_stride = 0);

// The stride that frames every `options.image_stride`-th of `images` pinhole images and at
// most `options.max_images` of them (0: no bound).
int EffectiveImageStride(const FrameOptions& options, size_t images);

// A frame row: its id, name (the exported file's stem) and parameters.
struct FrameRow {
  int64_t id = 0;
  std::string name;
  FrameSpec spec;
};

// Reads the frames of one camera at a time, with one prepared statement. A pinhole camera's
// frames are tiles of its image through its lens (`camera.pinhole`).
class FrameReader {
 public:
  explicit FrameReader(db::Database& db);
  std::vector<FrameRow> Of(const db::PanoramaRow& camera);

 private:
  db::Statement statement_;
};

// Replaces all frames (and the detections and instances made from them) inside `scope`.
FrameResult RunFrame(db::StageScope& scope, const FrameOptions& options);

}  // namespace sg3d
