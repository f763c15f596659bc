// Merging two objects or two rooms by hand (sg3d merge, sg3d serve --edit; docs/SERVE.md), and
// undoing it. A merge moves the merged node's faces and what hangs on it to the kept node and
// deletes it; it is one manual_change row (column 'merge', new_value the merged id) and one
// object_merge / room_merge row holding a snapshot of both nodes from before (migration 8).
//
// The kept node's measures, voxels and pairs are the attributes and relations stages' outputs:
// they are stale after a merge until those stages run again, which pipeline/review.h does in the
// same transaction.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"

namespace sg3d::db {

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
// NULL). Fails when that merge is no longer in force (undone, or its nodes rebuilt by a rerun),
// when a later merge into the same node is (undo that first), or when the merged id is taken.
// Returns (node type, kept id).
std::pair<std::string, int64_t> UndoMerge(Database& db, int64_t change_id,
                                          const std::string& changed_by);

// Change `change_id` when it is a merge or the undo of one (manual_change.column 'merge');
// nullopt for any other change, or none.
struct MergeChange {
  std::string node_type;
  int64_t kept = 0, merged = 0;
  bool undo = false;  // the undo of a merge: undoing it merges again
};
std::optional<MergeChange> ReadMergeChange(Database& db, int64_t change_id);

// A merge in force as a rerun sees it: both face sets from before it.
struct MergeRecord {
  int64_t change_id = 0;
  std::string changed_by;
  std::vector<int64_t> kept_faces, merged_faces;
};
// The merges in force on automatic nodes of `node_type` (those a rerun replaces), oldest
// first. The stage that makes those nodes reads them before it clears its outputs.
std::vector<MergeRecord> ReadMerges(Database& db, const std::string& node_type);

// The merges of `records` that apply to a new labelling of the faces (face_new[f]: face f's new
// node, −1 for none): in order, the new node that is the same thing as the kept face set and
// the one that is the same thing as the merged set (util/majority.h SameThings), when both exist
// and differ. Each found merge relabels the merged node's faces in `face_new`, so that later
// records and what else the rerun carries over (verdicts, categories) see the united node.
struct MatchedMerge {
  int32_t kept = 0, merged = 0;  // new node indices
  size_t record = 0;             // index into `records`
};
std::vector<MatchedMerge> MatchMerges(const std::vector<MergeRecord>& records,
                                      std::vector<int32_t>* face_new);

// Replaces `records` (all of them: those that matched nothing are dropped) by the matched merges
// made on the new nodes (ids[k]: new node k's id), each as a new change signed
// "<who> (carried over)". Returns how many were made.
size_t CarryMerges(Database& db, const std::string& node_type,
                   const std::vector<MergeRecord>& records,
                   const std::vector<MatchedMerge>& matched, const std::vector<int64_t>& ids);

// What people set on nodes that a rerun replaced, waiting in carried_edit (migration 8) for the
// new nodes: objects' hand-set class and verdict, rooms' hand-set category and name.
struct CarriedEdit {
  int64_t old_id = 0;
  std::vector<int64_t> faces;
  std::optional<std::string> cls, review, verified_at;  // objects
  std::optional<std::string> scene_category, name;      // rooms
};
// Reads the entries of `node_type` and deletes them: the stage gives each to the new node that
// is the same thing, if any, and the rest are dropped.
std::vector<CarriedEdit> TakeCarriedEdits(Database& db, const std::string& node_type);

}  // namespace sg3d::db
