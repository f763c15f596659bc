// People's edits across a rerun (docs/ARCHITECTURE.md, "People's changes"): the stage that makes
// a kind of node (project: objects; rooms: rooms) deletes the earlier nodes, and what people did
// to them waits for the new nodes that are the same things: merges and splits (made again in the
// order people made them), verdicts and hand-set classes of objects, categories and names of
// rooms (carried_edit, written by the stages' clear statements). A stage uses one Carrier:
//
//   scope.ClearOutputs();
//   edits::Carrier carrier(db, "object", face_new, n, &mesh);  // read, match
//   ... write new node k, with carrier.ClassOf(k, cls), then carrier.Record(k, id, cls) ...
//   carrier.Finish(&ids);  // merges and splits made again, split pieces' edits written
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "geometry/mesh.h"

namespace sg3d::edits {

using db::Database;

// A merge in force as a rerun sees it: both face sets from before it.
struct MergeRecord {
  int64_t change_id = 0;
  std::string changed_by;
  std::vector<int64_t> kept_faces, merged_faces;
};
// The merges in force on automatic nodes of `node_type` (those a rerun replaces), oldest
// first. The stage that makes those nodes reads them before it clears its outputs.
std::vector<MergeRecord> ReadMerges(Database& db, const std::string& node_type);

// A split in force as a rerun sees it (edits/split.h makes splits; object_split, migration 8).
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

struct Carried {
  size_t merges = 0, splits = 0;
  size_t edits = 0;  // new nodes (split pieces included) that took a verdict, class or name
};

class Carrier {
 public:
  // Reads what waits (after the stage's clear) and matches it against the new nodes: face_new[f]
  // is face f's new node (0 .. nodes − 1), −1 for none. Objects replay merges and splits (split
  // pieces are numbered from `nodes` on; `mesh` is the database's, for casting their instances),
  // rooms merges only; `replay` false replays none (rooms given with the scan). Edits carry to
  // the node that is the same thing once replays are made.
  Carrier(Database& db, const std::string& node_type, std::vector<int32_t> face_new,
          int32_t nodes, const Mesh* mesh = nullptr, bool replay = true);

  // What a person set on the earlier node that new node k is the same thing as; null if none.
  const CarriedEdit* EditOf(int32_t k) const;
  // The class new object k is written with: the person's if one is carried, else `automatic`.
  std::string ClassOf(int32_t k, const std::string& automatic) const;
  // After new node k is written as `id` with `automatic` (the class or name the stage gave):
  // objects take a carried verdict, and a hand-set class is recorded as a change on the new node;
  // rooms record a hand-set name likewise ("<who> (carried over)"), so that the next rerun
  // carries them again.
  void Record(int32_t k, int64_t id, const std::string& automatic);
  // Once every new node is written (ids[k]: node k's id): the records read are replaced by the
  // replays made on the new nodes, each a new change signed "<who> (carried over)" (records that
  // matched nothing are dropped); split pieces are appended to `ids` and take their own carried
  // edits.
  Carried Finish(std::vector<int64_t>* ids);

 private:
  Database& db_;
  std::string node_type_;
  const Mesh* mesh_;
  int32_t nodes_;
  std::vector<MergeRecord> merges_;
  std::vector<SplitRecord> splits_;
  std::vector<Replay> replays_;
  std::vector<CarriedEdit> edits_;
  std::map<int32_t, const CarriedEdit*> carried_;  // by new node or split piece
  std::optional<db::Statement> review_, record_;    // prepared once
  Carried counts_;
};

}  // namespace sg3d::edits
