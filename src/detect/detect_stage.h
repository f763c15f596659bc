// Stage 3, detect: runs a detector on every frame of every panorama and writes
// `detection` rows (COCO RLE masks over the frame) with score ≥ the threshold.
#pragma once

#include <string>

#include "db/stage_scope.h"
#include "detect/centernet_detector.h"
#include "detect/oracle_detector.h"

namespace sg3d {

struct DetectOptions {
  std::string detector =
      "oracle";                  // oracle (simulated; needs ground truth), import:FILE, centernet
  double score_threshold = 0.7;  // the paper keeps detections with score ≥ 0.7
  OracleOptions oracle;
  // The oracle's ground truth (an sg3d database, e.g. from `sg3d truth`) and its distractor
  // surfaces; empty: the scan's own (scan.json ground_truth). A dataset read in its own layout
  // has no sg3d ground truth, so the oracle needs these there.
  std::string oracle_truth, oracle_distractors;
  CenterNetOptions centernet;

  void Check() const;
  std::string ToJson() const;
  static DetectOptions FromJson(const std::string& text);  // ToJson's text back
};

struct DetectResult {
  size_t panoramas = 0, frames = 0, detections = 0, below_threshold = 0;
};

// Replaces all detections (and the instances made from them) inside `scope`.
DetectResult RunDetect(db::StageScope& scope, const DetectOptions& options);

}  // namespace sg3d
