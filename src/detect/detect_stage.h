// Stage 3, detect: runs a detector on every frame of every panorama and writes
// `detection` rows (COCO RLE masks over the frame) with score ≥ the threshold.
#pragma once

#include <optional>
#include <string>

#include "db/stage_scope.h"
#include "detect/centernet_detector.h"
#include "detect/oracle_detector.h"

namespace sg3d {

struct DetectOptions {
  std::string detector =
      "oracle";                  // oracle (simulated; needs ground truth), import:FILE, centernet
  // Detections scoring below this are not stored; none: the detector's own default
  // (DefaultScoreThreshold), as each detector's scores mean something else.
  std::optional<double> score_threshold;
  OracleOptions oracle;
  // The oracle's ground truth (an sg3d database, e.g. from `sg3d truth`) and its distractor
  // surfaces; empty: the scan's own (scan.json ground_truth). A dataset read in its own layout
  // has no sg3d ground truth, so the oracle needs these there.
  std::string oracle_truth, oracle_distractors;
  CenterNetOptions centernet;

  // The threshold in force: the one given, or the detector's default.
  double Threshold() const;
  void Check() const;
  std::string ToJson() const;
  static DetectOptions FromJson(const std::string& text);  // ToJson's text back
};

// The default score threshold of a detector (docs/FRAMING.md, "Score thresholds"): 0.7 for the
// oracle and imported results (the paper's, for Mask R-CNN's scores), 0.3 for CenterNet, whose
// heatmap peaks are its scores (its decoder keeps peaks from 0.3; real objects in panorama
// frames score 0.3–0.5, and 0.7 kept none of a real-scan panorama's 36).
double DefaultScoreThreshold(const std::string& detector);

struct DetectResult {
  size_t panoramas = 0, frames = 0, detections = 0, below_threshold = 0;
};

// Replaces all detections (and the instances made from them) inside `scope`.
DetectResult RunDetect(db::StageScope& scope, const DetectOptions& options);

}  // namespace sg3d
