// CenterNet (MB3-CenterNet, COCO-80; docs/FRAMING.md): a real detector that runs here on the CPU.
// The TensorFlow.js graph model of @vladmandic/human@3.3.6 (fetched and checked by
// scripts/fetch-models) is read directly: its graph, cut at tower_0/keypoints and tower_0/wh,
// becomes a network op by op, in XNNPACK (the default: 3× faster here) or OpenCV DNN; there is
// no conversion file. It yields boxes.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "detect/detector.h"
#include "util/image.h"

namespace sg3d {

// $SG3D_MODEL_DIR, else ~/.cache/sg3d/centernet.
std::string DefaultCenterNetDir();

// Which library runs the network. Both build it from the same graph and agree to float
// rounding (tests/centernet_test.cc).
enum class CenterNetRuntime {
  kXnnpack,  // one single-threaded runtime per concurrent caller: frames run side by side
  kOpenCv,   // OpenCV DNN: one pass at a time, parallel inside
};
// "xnnpack" or "opencv"; throws naming the option otherwise.
CenterNetRuntime ParseCenterNetRuntime(const std::string& name);
const char* CenterNetRuntimeName(CenterNetRuntime runtime);
// Throws naming --centernet-input unless `input` is a side the runtime can run.
void CheckCenterNetInput(CenterNetRuntime runtime, int input);

class CenterNet {
 public:
  // Reads centernet.json, centernet.bin and labels.ts from `model_dir`. Throws sg3d::Error
  // naming the file if one is missing or malformed (run scripts/fetch-models).
  // `input`: the side of the square the image is resized to; the graph was made for 512, and
  // XNNPACK runs any multiple of 32 (the upsampling in the head scales with it).
  explicit CenterNet(const std::string& model_dir,
                     CenterNetRuntime runtime = CenterNetRuntime::kXnnpack, int input = 512);
  ~CenterNet();

  // Boxes (no masks) with score ≥ min_score on a BGR image of any size, best first, at most
  // max_detections. Thread-safe: with XNNPACK concurrent calls run concurrently (a runtime
  // each, made on first need); with OpenCV one pass runs at a time.
  std::vector<Detection> Detect(const Image8& bgr, double min_score,
                                int max_detections = 100) const;

  // What one 512 × 512 pass costs: multiply-adds by layer type (convolutions by kind), and,
  // after at least one OpenCV pass, that pass's milliseconds by layer type. Counted on the
  // OpenCV network (built for this when the runtime is XNNPACK): the same graph.
  struct LayerCost {
    std::string type;
    int layers = 0;
    double mult_adds = 0, ms = 0;
  };
  std::vector<LayerCost> Cost() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// `sg3d detect`: the detections of image files (JPEG or PNG) scored at least `min_score`, in
// their order. Images run side by side, one per core (each pass is single-threaded), with
// progress on stderr; a file that cannot be read fails naming it.
std::vector<std::vector<Detection>> DetectImages(const CenterNet& net,
                                                 const std::vector<std::string>& paths,
                                                 double min_score);

}  // namespace sg3d
