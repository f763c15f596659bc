// sg3d eval: a prediction database against a ground-truth database of the same scan, by the
// COCO protocol (coco_eval.h) in two modalities: panoramas (instance masks per panorama) and
// the mesh (objects as face sets, IoU weighted by face area). docs/EVALUATION.md.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/coco_eval.h"
#include "util/rle.h"

namespace sg3d {

struct EvalOptions {
  // Which prediction instances: "project", "aggregate", "ground_truth", or empty for the latest
  // stage present (project if it ran, else aggregate).
  std::string stage;
};

struct EvalReport {
  std::string stage;  // the stage evaluated
  CocoResult panorama;
  std::optional<CocoResult> mesh;  // empty when the prediction has no objects
};

// Refuses databases of different scans (building.scan_checksum) naming both files.
EvalReport Evaluate(db::Database& gt, db::Database& pred, const EvalOptions& options);

std::string EvalToJson(const EvalReport& report);
std::string EvalToText(const EvalReport& report);

// Overlap of two masks of one size, by merging their runs.
double RleIoU(const Rle& a, const Rle& b);
// Overlap of two sorted face lists, each face weighing area[face].
double FaceSetIoU(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b,
                  const std::vector<double>& area);

}  // namespace sg3d
