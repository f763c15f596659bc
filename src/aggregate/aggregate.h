// Framing aggregation (paper §4 "Framing"; docs/FRAMING.md): detections of a panorama's frames are
// voted onto the panorama, relabelled by prevalence, painted per class and split into instances.
#pragma once

#include <string>
#include <vector>

#include "detect/detector.h"
#include "framing/frame_set.h"
#include "util/rle.h"

namespace sg3d {

struct AggregationOptions {
  // "distance": w = S / max(|C_d − C_j|, 1 px) (the paper); "score": w = S (the official code).
  std::string weighting = "distance";
  // Instances smaller than this share of the panorama are dropped (slivers where painted
  // detections of a class barely touch).
  double min_instance_fraction = 2e-5;
  // Instance score = overlap-weighted mean detection score × (1 − exp(−frames / this)).
  double support_frames = 3.0;

  void Check() const;
  std::string ToJson() const;
  static AggregationOptions FromJson(const std::string& text);  // ToJson's text back
};

struct FrameDetections {
  FrameSpec spec;
  std::vector<Detection> detections;  // a missing mask means the box
};

struct PanoInstanceResult {
  std::string cls;
  double score = 0;
  Rle mask;        // over the panorama
  int frames = 0;  // distinct frames whose detections overlap it
};

struct DetectionOutcome {
  double weight = 0;
  std::string final_cls;
  int instance = -1;  // index into instances, or −1
};

struct PanoramaAggregation {
  std::vector<PanoInstanceResult> instances;
  std::vector<std::vector<DetectionOutcome>> outcomes;  // per frame, per detection
};

// `wraps`: the image is a panorama, whose left and right edges meet (instances join across
// the seam); false for a pinhole camera's image, whose frames are tiles of it.
PanoramaAggregation AggregatePanorama(int pano_width, int pano_height,
                                      const std::vector<FrameDetections>& frames,
                                      const AggregationOptions& options, bool wraps = true);

}  // namespace sg3d
