// sg3d eval: a prediction database against a ground-truth database of the same scan, by the
// COCO protocol (coco_eval.h) in two modalities: panoramas (instance masks per panorama) and
// the mesh (objects as face sets, IoU weighted by face area). docs/EVALUATION.md.
#pragma once

#include <optional>
#include <set>
#include <string>
#include <vector>

#include "db/database.h"
#include "eval/coco_eval.h"
#include "geometry/structure.h"
#include "util/rle.h"

namespace sg3d {

struct EvalOptions {
  // Which prediction instances: "project", "aggregate", "ground_truth", or empty for the latest
  // stage present (project if it ran, else aggregate).
  std::string stage;
  // Only the objects people accepted (object.review = 'accepted', schema 7: sg3d serve --edit,
  // sg3d set) and the project stage's instances of them; the truth is whole.
  bool accepted_only = false;
  // More databases of the same mesh whose cameras' views count: a face weighs in the mesh
  // modality when a camera of the truth or of one of these sees it (first hits from their stored
  // poses). Two captures of one building (a walk's gt.db, the panoramas' gt.db) are then scored
  // on the same faces; each alone weighs only what its own cameras see. Not owned.
  std::vector<db::Database*> seen_by;
};

// Rooms against the true rooms, by floor area: each face facing up (n_z > 0.9) weighs its
// area, so a room is its floor (and what stands on it). docs/EVALUATION.md.
struct RoomEval {
  size_t gt_rooms = 0, pred_rooms = 0, matched = 0;
  double mean_iou = 0;         // over true rooms, one-to-one matches (0 where unmatched)
  size_t over_segmented = 0;   // true rooms split among ≥ 2 predicted rooms
  size_t under_segmented = 0;  // predicted rooms that merge ≥ 2 true rooms
  // True rooms swallowed whole: unmatched (or matched below IoU 0.5), with at least half of
  // their area inside one predicted room that is another true room's match. A closet a tenth
  // of its neighbour's size is not "part of" the merged room above, but it is swallowed.
  size_t swallowed = 0;
  std::optional<double> category_accuracy;  // over matches with IoU ≥ 0.5
  std::vector<int32_t> truth_of_pred;       // each predicted room's matched true room, −1: none
  // Cameras both sides place in a room (by name): those whose predicted room is the match of
  // their true room.
  size_t cameras = 0, cameras_in_right_room = 0;
};

// Overlap of rooms given as per-face labels (−1: none) of one mesh, faces weighted by `area`.
// Categories are indexed by label; empty strings never match.
RoomEval EvaluateRoomLabels(const std::vector<int32_t>& gt, const std::vector<std::string>& gt_cat,
                            const std::vector<int32_t>& pred,
                            const std::vector<std::string>& pred_cat,
                            const std::vector<double>& area);

// Counts (docs/EVALUATION.md): every object the prediction asserts, no score cut. Objects are
// face sets; `room` indexes the true rooms (the one holding most of the object's face area).
struct CountObject {
  std::string cls;
  int32_t room = -1;
  std::vector<uint32_t> faces;  // sorted
  int64_t id = 0;               // object.id, for the report
  double score = 0;
};
struct CountCell {
  std::string room, cls;
  size_t predicted = 0, truth = 0;
};
struct CountEval {
  size_t gt_objects = 0, pred_objects = 0;
  size_t matched = 0;  // one to one, same class, mesh IoU ≥ 0.5
  // Undefined (empty) when their denominator is 0.
  std::optional<double> precision, recall, f1, pred_per_true;
  std::vector<CountCell> cells;  // (true room, class) with a true or a predicted object
  size_t exact_cells = 0;
  std::optional<double> exact_share, mean_abs_error;  // over `cells`
  // Every predicted object with the id of the true object it matched (empty: none).
  struct Match {
    int64_t id = 0;
    std::string cls;
    double score = 0;
    std::optional<int64_t> truth;
  };
  std::vector<Match> objects;
};

// `area` weighs faces in the IoU (as the mesh AP does); `room_names` names the true rooms.
CountEval EvaluateCounts(const std::vector<CountObject>& gt, const std::vector<CountObject>& pred,
                         const std::vector<std::string>& room_names,
                         const std::vector<double>& area);

// Registration error of the panoramas against the true poses (the ground truth's cameras, by
// name), as registered and as the project stage refined them; medians over the cameras.
struct PoseEval {
  size_t cameras = 0;
  size_t improved = 0;  // cameras whose refined rotation is closer to the truth than registered
  double registered_deg = 0, refined_deg = 0;  // median rotation error, degrees
  double registered_m = 0, refined_m = 0;      // median position error, metres
};

// The structure classes (face_structure: wall, floor, ceiling, door, window) against the
// truth's, faces weighted by area (docs/EVALUATION.md): per class that either side has, IoU; and
// the share of the truth's structure area the prediction gives the right class.
struct StructureEval {
  double truth_area = 0, right_area = 0;  // m²
  std::vector<std::pair<std::string, double>> iou;  // by class, in StructureClass order
};
// Per-face classes of one mesh (kNone: none), faces weighted by `area`.
StructureEval EvaluateStructureLabels(const std::vector<StructureClass>& gt,
                                      const std::vector<StructureClass>& pred,
                                      const std::vector<double>& area);

struct EvalReport {
  std::string stage;           // the stage evaluated
  bool accepted_only = false;  // only objects people accepted (EvalOptions)
  std::vector<std::string> seen_by;  // paths of EvalOptions::seen_by
  CocoResult panorama;
  std::optional<CocoResult> mesh;   // empty when the prediction has no objects
  std::optional<CountEval> counts;  // with the mesh modality (stage project or ground_truth)
  std::optional<RoomEval> rooms;    // empty when either side has no rooms
  std::optional<PoseEval> poses;    // empty when no pose was refined
  std::optional<StructureEval> structure;  // empty when either side has no structure classes
  // The truth's annotated classes (a dataset annotated with fewer than COCO's): predictions of
  // other classes are not scored. Empty: all.
  std::set<std::string> classes;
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
