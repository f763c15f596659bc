#include "edits/merge.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "sql/merge_sql.h"
#include "util/error.h"
#include "util/majority.h"
#include "util/rle.h"

namespace sg3d::edits {

using db::Statement;
using db::Transaction;

namespace {

using Json = nlohmann::json;

// The merged object's instances: united with the kept object's in the same panorama and stage,
// or handed to the kept object.
void MoveInstances(Database& db, int64_t kept, int64_t merged) {
  struct Moved {
    int64_t id, camera;
    std::optional<double> score;
    std::string rle;
    int width, height;
    std::optional<int64_t> into;  // the kept object's instance there, its mask and score
    std::string into_rle;
    std::optional<double> into_score;
  };
  std::vector<Moved> moved;
  {
    Statement s = db.Prepare(sql::kMergeObjectInstances);
    s.BindAll(kept, merged);
    while (s.Step()) {
      moved.push_back({s.Int(0), s.Int(1), s.OptDouble(3), s.Text(4), static_cast<int>(s.Int(5)),
                       static_cast<int>(s.Int(6)), s.OptInt(7), s.IsNull(8) ? "" : s.Text(8),
                       s.OptDouble(9)});
    }
  }
  Statement unite = db.Prepare(sql::kMergeUniteInstance);
  Statement remove = db.Prepare(sql::kMergeDeleteInstance);
  Statement move = db.Prepare(sql::kMergeMoveInstance);
  for (const Moved& m : moved) {
    if (!m.into) {
      move.Run(m.id, kept);
      continue;
    }
    std::vector<uint8_t> a = DecodeMask(RleFromString(m.into_rle, m.height, m.width));
    const std::vector<uint8_t> b = DecodeMask(RleFromString(m.rle, m.height, m.width));
    for (size_t i = 0; i < a.size(); ++i) a[i] |= b[i];
    const Rle both = EncodeMask(a.data(), m.height, m.width);
    int x, y, w, h;
    both.BoundingBox(&x, &y, &w, &h);
    std::optional<double> score = m.into_score;
    if (m.score && (!score || *m.score > *score)) score = m.score;
    unite.Run(*m.into, score, static_cast<int64_t>(both.Area()), x, y, w, h, RleToString(both));
    remove.Run(m.id);
  }
}

}  // namespace

bool IsObjectNode(const std::string& node_type) {
  if (node_type == "object") return true;
  if (node_type == "room") return false;
  Fail("merge: unknown node type '", node_type, "' (expected object or room)");
}

int64_t ApplyMerge(Database& db, const Merge& m) {
  const bool object = IsObjectNode(m.node_type);
  const std::string what = m.node_type + " ";
  if (m.kept == m.merged) Fail("merge: ", what, m.kept, " cannot be merged into itself");
  Transaction txn(db);
  Statement exists = db.Prepare(object ? sql::kMergeObjectExists : sql::kMergeRoomExists);
  exists.BindAll(m.kept);
  if (!exists.Step()) Fail("merge: no ", what, m.kept);
  const int64_t building = exists.Int(0);
  const std::optional<int64_t> floor = object ? std::nullopt : exists.OptInt(1);
  exists.BindAll(m.merged);
  if (!exists.Step()) Fail("merge: no ", what, m.merged);
  if (exists.Int(0) != building) {
    Fail("merge: ", what, m.kept, " and ", m.merged, " are in different buildings");
  }
  if (!object && floor && exists.OptInt(1) && *floor != *exists.OptInt(1)) {
    Fail("merge: rooms ", m.kept, " and ", m.merged, " are on different floors");
  }
  exists.Reset();

  Statement snap = db.Prepare(object ? sql::kMergeObjectSnapshot : sql::kMergeRoomSnapshot);
  if (object) {
    snap.BindAll(m.kept, m.merged, InstanceSnapshot(db, {m.kept, m.merged}));
  } else {
    snap.BindAll(m.kept, m.merged);
  }
  SG3D_CHECK(snap.Step(), "no snapshot");
  const std::string snapshot = snap.Text(0);
  snap.Reset();

  if (object) {
    MoveInstances(db, m.kept, m.merged);
    db.RunScript(sql::kMergeMoveObjectFaces, m.kept, m.merged);
    db.RunScript(sql::kMergeUpdateKeptObject, m.kept, m.merged);
    db.RunScript(sql::kMergeDeleteObject, m.merged, m.kept);
  } else {
    db.RunScript(sql::kMergeMoveRoomFaces, m.kept, m.merged);
    db.RunScript(sql::kMergeMoveRoomChildren, m.kept, m.merged);
    db.RunScript(sql::kMergeDeleteRoom, m.merged, m.kept);
  }
  db.RunScript(sql::kMergeRecordChange, m.node_type, m.kept, std::nullopt, m.merged, m.changed_by);
  const int64_t change = db.LastInsertRowId();
  db.RunScript(object ? sql::kMergeInsertObjectMerge : sql::kMergeInsertRoomMerge, change, m.kept,
               m.merged, snapshot);
  txn.Commit();
  return change;
}

std::optional<MergeChange> ReadMergeChange(Database& db, int64_t change_id) {
  Statement c = db.Prepare(sql::kMergeChange);
  c.BindAll(change_id);
  if (!c.Step() || c.Text(2) != "merge") return std::nullopt;
  MergeChange m;
  m.node_type = c.Text(0);
  m.kept = c.Int(1);
  m.undo = c.IsNull(4);
  m.merged = m.undo ? c.Int(3) : c.Int(4);
  return m;
}

std::string ChangeColumn(Database& db, int64_t change_id) {
  Statement c = db.Prepare(sql::kMergeChange);
  c.BindAll(change_id);
  return c.Step() ? c.Text(2) : "";
}

std::pair<std::string, int64_t> UndoMerge(Database& db, int64_t change_id,
                                          const std::string& changed_by) {
  Transaction txn(db);
  Statement c = db.Prepare(sql::kMergeChange);
  c.BindAll(change_id);
  if (!c.Step()) Fail("undo: no change ", change_id);
  const std::string node_type = c.Text(0);
  if (c.Text(2) != "merge" || c.IsNull(4)) {
    Fail("undo: change ", change_id, " is not a merge");
  }
  c.Reset();
  const bool object = IsObjectNode(node_type);
  Statement f = db.Prepare(object ? sql::kMergeObjectInForce : sql::kMergeRoomInForce);
  f.BindAll(change_id);
  if (!f.Step()) {
    Fail("undo: merge ", change_id,
         " is no longer in force (it was undone, or a rerun rebuilt its ", node_type,
         "s: undo the change that carried it over)");
  }
  const int64_t kept = f.Int(0), merged = f.Int(1);
  const std::string snapshot = f.Text(2);
  if (f.Int(3) != change_id) {
    Fail("undo: a later merge or split (change ", f.Int(3), ") involves ", node_type, " ", kept,
         ": undo that first");
  }
  if (!f.Int(4)) {
    Fail("undo: ", node_type, " ", kept, " of merge ", change_id,
         " is gone: a rerun is replacing the ", node_type,
         "s, and the merge is made again when the stage that makes them runs");
  }
  f.Reset();
  Statement exists = db.Prepare(object ? sql::kMergeObjectExists : sql::kMergeRoomExists);
  exists.BindAll(merged);
  if (exists.Step()) {
    Fail("undo: ", node_type, " ", merged, " exists again, so merge ", change_id,
         " cannot be undone");
  }
  exists.Reset();
  db.RunScript(object ? sql::kMergeRestoreObject : sql::kMergeRestoreRoom, snapshot, kept);
  RestoreSnapshotRows(db, snapshot);
  db.RunScript(object ? sql::kMergeDeleteObjectMerge : sql::kMergeDeleteRoomMerge, change_id);
  db.RunScript(sql::kMergeRecordChange, node_type, kept, merged, std::nullopt, changed_by);
  txn.Commit();
  return {node_type, kept};
}

std::string InstanceSnapshot(Database& db, const std::vector<int64_t>& objects) {
  Statement s = db.Prepare(sql::kSnapshotInstances);
  s.BindAll(Json(objects).dump());
  SG3D_CHECK(s.Step(), "no instance snapshot");
  return s.Text(0);
}

void RestoreSnapshotRows(Database& db, const std::string& snapshot) {
  db.RunScript(sql::kRestoreSnapshotRows, snapshot);
}

}  // namespace sg3d::edits
