// Merging two objects or two rooms by hand (sg3d merge, sg3d serve --edit; docs/SERVE.md), and
// undoing it; what reruns need to make people's merges and splits again, and the other edits
// they carry (carried_edit). A merge moves the merged node's faces and what hangs on it to the kept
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
// NULL). Fails when that merge is no longer in force (undone, or carried over by a rerun), when
// a later merge or split involves the kept node (undo that first), when the kept node is gone (a
// rerun is replacing it) or when the merged id is taken.
// Returns (node type, kept id).
std::pair<std::string, int64_t> UndoMerge(Database& db, int64_t change_id,
                                          const std::string& changed_by);

// Puts back the pano_instance and attribute rows a snapshot (JSON: "instances", "attributes")
// holds, ids included: the part of an undo that merges and splits (mvc/split.h) share.
void RestoreSnapshotRows(Database& db, const std::string& snapshot);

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

// A merge in force as a rerun sees it: both face sets from before it.
struct MergeRecord {
  int64_t change_id = 0;
  std::string changed_by;
  std::vector<int64_t> kept_faces, merged_faces;
};
// The merges in force on automatic nodes of `node_type` (those a rerun replaces), oldest
// first. The stage that makes those nodes reads them before it clears its outputs.
std::vector<MergeRecord> ReadMerges(Database& db, const std::string& node_type);

// A split in force as a rerun sees it (mvc/split.h makes splits; object_split, migration 8).
struct SplitRecord {
  int64_t change_id = 0;
  std::string changed_by;
  std::string cls;                          // the new object's class
  std::vector<int64_t> faces, split_faces;  // the object's faces before, and those split off
};
// The splits in force on automatic objects (or on objects a rerun deleted), oldest first.
std::vector<SplitRecord> ReadSplits(Database& db);

// People's merges and splits made again on a new labelling of the faces (face_new[f]: face f's
// new node, −1 for none), in the order people made them (by change id). A merge applies when the
// new node that is the same thing as the kept face set (util/majority.h SameThings) and the one
// that is the same thing as the merged set both exist and differ; it relabels the merged node's
// faces. A split applies when a new node is the same thing as the split object's faces before
// the split and holds some, not all, of the split faces; they get the label `next_label`, then
// the next. Later records and what else the rerun carries over (verdicts, categories) see the
// result.
struct Replay {
  bool split = false;
  size_t record = 0;           // index into the merges or the splits
  int32_t node = 0;            // merge: the kept node; split: the node split
  int32_t other = 0;           // merge: the merged node; split: the new node's label
  std::vector<int64_t> faces;  // split: the faces the new node takes
};
std::vector<Replay> MatchReplays(const std::vector<MergeRecord>& merges,
                                 const std::vector<SplitRecord>& splits,
                                 std::vector<int32_t>* face_new, int32_t next_label);

// Replaces the records read (all: those that matched nothing are dropped) by the replays made on
// the new nodes (ids[k]: new node k's id), each as a new change signed "<who> (carried over)".
// `split` makes a split (mvc/split.h) and returns the new node's id, appended to `ids`: the
// labels of MatchReplays. Returns the merges and the splits made.
struct Carried {
  size_t merges = 0, splits = 0;
};
Carried CarryReplays(Database& db, const std::string& node_type,
                     const std::vector<MergeRecord>& merges, const std::vector<SplitRecord>& splits,
                     const std::vector<Replay>& replays, std::vector<int64_t>* ids,
                     const std::function<int64_t(int64_t node, const std::vector<int64_t>& faces,
                                                 const SplitRecord& record)>& split);

// What people set on nodes that a rerun replaced, waiting in carried_edit (migration 8) for the
// new nodes: objects' hand-set class and verdict, rooms' hand-set category and name.
struct CarriedEdit {
  int64_t old_id = 0;
  std::vector<int64_t> faces;
  std::optional<std::string> cls, review, verified_at;  // objects
  std::optional<std::string> scene_category, name;      // rooms
  std::string changed_by;                               // who made the node's latest change
};
// Reads the entries of `node_type` and deletes them: the stage gives each to the new node that
// is the same thing, if any, and the rest are dropped.
std::vector<CarriedEdit> TakeCarriedEdits(Database& db, const std::string& node_type);

}  // namespace sg3d::db
