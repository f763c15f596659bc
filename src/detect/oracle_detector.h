// The `oracle` detector: a SIMULATED detector for scans with ground truth (synthetic scans).
// It exists for evaluation and tests only and is reported as simulated everywhere.
//
// For each frame it samples the panorama's true instance map (gt.db pano_instance rows of stage
// ground_truth) and degrades it with a seeded error model built on the paper's observations
// (docs/ORACLE.md): objects cut by the frame border are missed and mislabelled more often the
// more they are cut; detections far from the frame centre and truncated ones score lower; small
// objects are missed; similar classes are confused; the mirror and the picture of the scan
// cause false detections in some views; random false detections appear; mask boundaries are
// noisy.
#pragma once

#include <cstdint>
#include <memory>
#include <string>

#include "detect/detector.h"

namespace sg3d {

struct OracleOptions {
  uint64_t seed = 1;
  double min_area_fraction = 0.0008;       // objects below this share of the frame are missed
  double miss_base = 0.04;                 // miss probability of a fully visible object
  double miss_truncation = 0.7;            // + this × truncated fraction
  double confusion_base = 0.05;            // mislabel probability of a fully visible object
  double confusion_truncation = 0.45;      // + this × truncated fraction
  double score_max = 0.98;                 // score of a centred, whole object
  double score_center_penalty = 0.22;      // − this × distance from the centre (1 = corner)
  double score_truncation_penalty = 0.35;  // − this × truncated fraction
  double score_noise = 0.04;               // σ of the score noise
  int boundary_noise_px = 2;               // masks are dilated or eroded by up to this
  double distractor_rate = 0.5;            // chance a frame that sees the mirror/picture fires
  double spurious_rate = 0.04;             // random false detections per frame (Poisson mean)

  void Check() const;
  std::string ToJson() const;
  static OracleOptions FromJson(const std::string& text);  // ToJson's text back
};

// `gt_db`: the ground-truth database; `distractors`: distractors.json, or empty.
std::unique_ptr<Detector> MakeOracleDetector(const std::string& gt_db,
                                             const std::string& distractors,
                                             const OracleOptions& options);

}  // namespace sg3d
