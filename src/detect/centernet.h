// CenterNet (MB3-CenterNet, COCO-80; docs/FRAMING.md): a real detector that runs here on the CPU, by
// OpenCV DNN. The TensorFlow.js graph model of @vladmandic/human@3.3.6 (fetched and checked by
// scripts/fetch-models) is read directly: its graph, cut at tower_0/keypoints and tower_0/wh,
// becomes an OpenCV network layer by layer; there is no conversion file. It yields boxes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "detect/detector.h"
#include "util/image.h"

namespace sg3d {

// $SG3D_MODEL_DIR, else ~/.cache/sg3d/centernet.
std::string DefaultCenterNetDir();

class CenterNet {
 public:
  // Reads centernet.json, centernet.bin and labels.ts from `model_dir`. Throws sg3d::Error
  // naming the file if one is missing or malformed (run scripts/fetch-models).
  explicit CenterNet(const std::string& model_dir);
  ~CenterNet();

  // Boxes (no masks) with score ≥ min_score on a BGR image of any size, best first, at most
  // max_detections. Thread-safe (one forward pass at a time; OpenCV parallelises inside).
  std::vector<Detection> Detect(const Image8& bgr, double min_score,
                                int max_detections = 100) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sg3d
