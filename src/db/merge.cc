#include "db/merge.h"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "sql/merge_sql.h"
#include "util/error.h"
#include "util/majority.h"
#include "util/rle.h"

namespace sg3d::db {

namespace {

using Json = nlohmann::json;

bool IsObject(const std::string& node_type) {
  if (node_type == "object") return true;
  if (node_type == "room") return false;
  Fail("merge: unknown node type '", node_type, "' (expected object or room)");
}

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

std::vector<int64_t> Ids(const Json& array) {
  std::vector<int64_t> out;
  for (const Json& v : array) out.push_back(v.get<int64_t>());
  return out;
}

}  // namespace

int64_t ApplyMerge(Database& db, const Merge& m) {
  const bool object = IsObject(m.node_type);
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
  snap.BindAll(m.kept, m.merged);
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
  const bool object = IsObject(node_type);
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

void RestoreSnapshotRows(Database& db, const std::string& snapshot) {
  db.RunScript(sql::kRestoreSnapshotRows, snapshot);
}

std::vector<MergeRecord> ReadMerges(Database& db, const std::string& node_type) {
  Statement s = db.Prepare(IsObject(node_type) ? sql::kMergesObject : sql::kMergesRoom);
  std::vector<MergeRecord> out;
  while (s.Step()) {
    const Json j = Json::parse(s.Text(2), nullptr, false);
    SG3D_CHECK(!j.is_discarded() && j.contains("kept_faces") && j.contains("merged_faces"),
               "merge ", s.Int(0), ": snapshot without face sets");
    out.push_back(
        {s.Int(0), s.IsNull(1) ? "" : s.Text(1), Ids(j["kept_faces"]), Ids(j["merged_faces"])});
  }
  return out;
}

std::vector<SplitRecord> ReadSplits(Database& db) {
  Statement s = db.Prepare(sql::kMergeSplits);
  std::vector<SplitRecord> out;
  while (s.Step()) {
    const Json j = Json::parse(s.Text(2), nullptr, false);
    SG3D_CHECK(!j.is_discarded() && j.contains("faces") && j.contains("split_faces") &&
                   j.contains("class") && j["class"].is_string(),
               "split ", s.Int(0), ": snapshot without face sets or class");
    out.push_back({s.Int(0), s.IsNull(1) ? "" : s.Text(1), j["class"].get<std::string>(),
                   Ids(j["faces"]), Ids(j["split_faces"])});
  }
  return out;
}

std::vector<Replay> MatchReplays(const std::vector<MergeRecord>& merges,
                                 const std::vector<SplitRecord>& splits,
                                 std::vector<int32_t>* face_new, int32_t next_label) {
  std::vector<std::pair<int64_t, Replay>> order;  // by change id
  for (size_t r = 0; r < merges.size(); ++r) order.push_back({merges[r].change_id, {false, r}});
  for (size_t r = 0; r < splits.size(); ++r) order.push_back({splits[r].change_id, {true, r}});
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Replay> out;
  std::vector<int32_t>& label = *face_new;
  for (auto& [change, p] : order) {
    SameThings same(label);
    if (!p.split) {
      const MergeRecord& m = merges[p.record];
      for (int64_t f : m.kept_faces) same.Add(0, f);
      for (int64_t f : m.merged_faces) same.Add(1, f);
      const std::map<int64_t, int32_t> match = same.Matches();
      if (!match.count(0) || !match.count(1) || match.at(0) == match.at(1)) continue;
      p.node = match.at(0), p.other = match.at(1);
      std::replace(label.begin(), label.end(), p.other, p.node);
    } else {
      const SplitRecord& sp = splits[p.record];
      for (int64_t f : sp.faces) same.Add(0, f);
      const std::map<int64_t, int32_t> match = same.Matches();
      if (!match.count(0)) continue;
      p.node = match.at(0);
      size_t held = 0;
      for (int32_t l : label) held += l == p.node;
      for (int64_t f : sp.split_faces) {
        if (f >= 0 && f < static_cast<int64_t>(label.size()) && label[f] == p.node) {
          p.faces.push_back(f);
        }
      }
      if (p.faces.empty() || p.faces.size() == held) continue;
      p.other = next_label++;
      for (int64_t f : p.faces) label[f] = p.other;
    }
    out.push_back(std::move(p));
  }
  return out;
}

Carried CarryReplays(Database& db, const std::string& node_type,
                     const std::vector<MergeRecord>& merges, const std::vector<SplitRecord>& splits,
                     const std::vector<Replay>& replays, std::vector<int64_t>* ids,
                     const std::function<int64_t(int64_t node, const std::vector<int64_t>& faces,
                                                 const SplitRecord& record)>& split) {
  const bool object = IsObject(node_type);
  for (const MergeRecord& r : merges) {
    db.RunScript(object ? sql::kMergeDeleteObjectMerge : sql::kMergeDeleteRoomMerge, r.change_id);
  }
  for (const SplitRecord& r : splits) db.RunScript(sql::kMergeDeleteSplit, r.change_id);
  Carried carried;
  auto id = [ids](int32_t k) {
    SG3D_CHECK(k >= 0 && static_cast<size_t>(k) < ids->size(),
               "a merge or split carried to a node that was not written");
    return (*ids)[k];
  };
  for (const Replay& p : replays) {
    if (!p.split) {
      ApplyMerge(db, {node_type, id(p.node), id(p.other),
                      merges.at(p.record).changed_by + " (carried over)"});
      ++carried.merges;
    } else {
      SG3D_CHECK(object && split && static_cast<size_t>(p.other) == ids->size(),
                 "a split carried out of order");
      ids->push_back(split(id(p.node), p.faces, splits.at(p.record)));
      ++carried.splits;
    }
  }
  return carried;
}

std::vector<CarriedEdit> TakeCarriedEdits(Database& db, const std::string& node_type) {
  IsObject(node_type);
  std::vector<CarriedEdit> out;
  {
    Statement s = db.Prepare(sql::kCarriedEdits);
    s.BindAll(node_type);
    auto text = [&s](int c) {
      return s.IsNull(c) ? std::nullopt : std::optional<std::string>(s.Text(c));
    };
    while (s.Step()) {
      const Json faces = Json::parse(s.Text(1), nullptr, false);
      SG3D_CHECK(faces.is_array(), "carried_edit for ", node_type, " ", s.Int(0),
                 ": faces are not a JSON array");
      out.push_back({s.Int(0), Ids(faces), text(2), text(3), text(4), text(5), text(6),
                     text(7).value_or("")});
    }
  }
  db.RunScript(sql::kDropCarriedEdits, node_type);
  return out;
}

}  // namespace sg3d::db
