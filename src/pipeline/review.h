// A person's merge of two objects or two rooms, or an undo (edits/merge.h, edits/edit.h), together with
// the stages whose outputs it makes stale: the attributes stage (the kept node's measures and
// voxels) and the relations stage (its pairs), each run again when its outputs are current,
// with the options of its recorded run. Merge and reruns are one transaction: a failing rerun
// leaves the database as it was before the merge. sg3d merge and sg3d serve --edit use it.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>

#include "edits/merge.h"
#include "edits/reshape.h"
#include "edits/split.h"

namespace sg3d {

// Returns the change's id; `report` gets each rerun stage's line.
int64_t MergeNodes(db::Database& db, const edits::Merge& merge,
                   const std::function<void(const std::string&)>& report);

// Splits faces off an object (edits/split.h) the same way; returns (change id, new object id).
std::pair<int64_t, int64_t> SplitObject(db::Database& db, const edits::Split& split,
                                        const std::function<void(const std::string&)>& report);

// A drawn mask or an added object (edits/reshape.h) the same way; returns (change id, object id).
std::pair<int64_t, int64_t> ReshapeObject(db::Database& db, const edits::Reshape& reshape,
                                          const std::function<void(const std::string&)>& report);

// The faces a mask drawn on camera `camera`'s view `spec` covers (edits::FacesOfMask, against
// the database's mesh), made the object's (`reshape.object`, or a new one of `reshape.cls`):
// the faces it covers are added, those of its own the view sees outside the mask removed. One
// transaction with the reruns, like ReshapeObject. An empty mask is refused.
std::pair<int64_t, int64_t> DrawMask(db::Database& db, edits::Reshape reshape,
                                     const Pose& world_from_camera, const PinholeModel& model,
                                     const std::vector<uint8_t>& mask,
                                     const std::function<void(const std::string&)>& report);

// Undoes change `change_id` of manual_change, itself recorded as a change: a column takes back
// its value from before (edits::UndoEdit); a merge is undone (edits::UndoMerge) and the undo of a
// merge merges again, a split is undone (edits/split.h), a drawn mask or added object too
// (edits/reshape.h), each with the reruns above. Returns the node's
// type and id (the kept node's for a merge).
std::pair<std::string, int64_t> UndoChange(db::Database& db, int64_t change_id,
                                           const std::string& changed_by,
                                           const std::function<void(const std::string&)>& report);

}  // namespace sg3d
