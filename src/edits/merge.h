// Merging two objects or two rooms by hand (sg3d merge, sg3d serve --edit; docs/SERVE.md), and
// undoing it (reruns make people's merges again through edits/carry.h). A merge moves the merged node's faces and what hangs on it to the kept
// node and deletes it; it is one manual_change row (column 'merge', new_value the merged id) and
// one object_merge / room_merge row holding a snapshot of both nodes from before (migration 8).
//
// The kept node's measures, voxels and pairs are the attributes and relations stages' outputs:
// they are stale after a merge until those stages run again, which pipeline/review.h does in the
// same transaction.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"

namespace sg3d::edits {

using db::Database;

// True for "object", false for "room"; fails naming any other node type.
bool IsObjectNode(const std::string& node_type);

struct Merge {
  std::string node_type;  // object or room
  int64_t kept = 0;       // stays, with both nodes' faces
  int64_t merged = 0;     // is deleted
  std::string changed_by;
};

// One transaction (a savepoint inside another). Objects: the merged object's instances are
// united with the kept object's instance of the same panorama and stage (masks OR-ed), or become
// the kept object's (with its class); the kept object takes the better score, the more views and
// the room holding most of its faces. Rooms: both must be on one floor; the merged room's objects
// and cameras move. The merged node's voxels, pairs and user attributes go (an undo brings the
// attributes back); merges it held move to the kept node. Returns the change's id. Fails naming
// the node for an unknown type, a missing node, the same node twice or another building.
int64_t ApplyMerge(Database& db, const Merge& merge);

// Undoes merge change `change_id`: the merged node comes back with its id, row, faces,
// instances (objects), children (rooms) and user attributes, and the kept node's changed columns
// take their old values. Recorded as a change (column 'merge', old_value the merged id, new_value
// NULL). Fails when that merge is no longer in force (undone, or carried over by a rerun), when
// a later merge or split involves the kept node (undo that first), when the kept node is gone (a
// rerun is replacing it) or when the merged id is taken.
// Returns (node type, kept id).
std::pair<std::string, int64_t> UndoMerge(Database& db, int64_t change_id,
                                          const std::string& changed_by);

// Puts back the pano_instance and attribute rows a snapshot (JSON: "instances", "attributes")
// holds, ids included: the part of an undo that merges and splits (edits/split.h) share.
void RestoreSnapshotRows(Database& db, const std::string& snapshot);
// The pano_instance rows of `objects` as a snapshot holds them: a JSON array of row objects.
std::string InstanceSnapshot(Database& db, const std::vector<int64_t>& objects);

// Change `change_id` when it is a merge or the undo of one (manual_change.column 'merge');
// nullopt for any other change, or none.
struct MergeChange {
  std::string node_type;
  int64_t kept = 0, merged = 0;
  bool undo = false;  // the undo of a merge: undoing it merges again
};
std::optional<MergeChange> ReadMergeChange(Database& db, int64_t change_id);
// The column of change `change_id` ("merge", "split", "class", ...); "" when there is none.
std::string ChangeColumn(Database& db, int64_t change_id);

}  // namespace sg3d::edits
