#include "edits/carry.h"

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>

#include "edits/merge.h"
#include "edits/split.h"
#include "raycast/raycast_scene.h"
#include "sql/carry_sql.h"
#include "sql/merge_sql.h"
#include "util/error.h"
#include "util/majority.h"

namespace sg3d::edits {

using db::Statement;
using db::Transaction;
using Json = nlohmann::json;

namespace {

std::vector<int64_t> Ids(const Json& array) {
  std::vector<int64_t> out;
  for (const Json& v : array) out.push_back(v.get<int64_t>());
  return out;
}

}  // namespace

std::vector<MergeRecord> ReadMerges(Database& db, const std::string& node_type) {
  Statement s = db.Prepare(IsObjectNode(node_type) ? sql::kMergesObject : sql::kMergesRoom);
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

std::vector<CarriedEdit> TakeCarriedEdits(Database& db, const std::string& node_type) {
  IsObjectNode(node_type);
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

Carrier::Carrier(Database& db, const std::string& node_type, std::vector<int32_t> face_new,
                 int32_t nodes, const Mesh* mesh, bool replay)
    : db_(db), node_type_(node_type), mesh_(mesh), nodes_(nodes) {
  const bool object = IsObjectNode(node_type);
  if (replay) {
    merges_ = ReadMerges(db, node_type);
    if (object) splits_ = ReadSplits(db);
    replays_ = MatchReplays(merges_, splits_, &face_new, nodes);
  }
  edits_ = TakeCarriedEdits(db, node_type);
  SameThings same(face_new);
  for (size_t e = 0; e < edits_.size(); ++e) {
    for (int64_t f : edits_[e].faces) same.Add(static_cast<int64_t>(e), f);
  }
  for (const auto& [e, k] : same.Matches()) carried_[k] = &edits_[e];
  if (object) review_.emplace(db.Prepare(sql::kCarryReview));
  record_.emplace(db.Prepare(object ? sql::kCarryRecordClass : sql::kCarryRecordName));
}

const CarriedEdit* Carrier::EditOf(int32_t k) const {
  const auto it = carried_.find(k);
  return it == carried_.end() ? nullptr : it->second;
}

std::string Carrier::ClassOf(int32_t k, const std::string& automatic) const {
  const CarriedEdit* e = EditOf(k);
  return e && e->cls ? *e->cls : automatic;
}

void Carrier::Record(int32_t k, int64_t id, const std::string& automatic) {
  const CarriedEdit* e = EditOf(k);
  if (!e) return;
  const std::string who = e->changed_by + " (carried over)";
  if (review_) {
    review_->Run(id, e->review, e->verified_at);
    if (e->cls) record_->Run(id, automatic, *e->cls, who);
  } else if (e->name) {
    record_->Run(id, automatic, *e->name, who);
  }
  ++counts_.edits;
}

Carried Carrier::Finish(std::vector<int64_t>* ids) {
  const bool object = IsObjectNode(node_type_);
  for (const MergeRecord& r : merges_) {
    db_.RunScript(object ? sql::kMergeDeleteObjectMerge : sql::kMergeDeleteRoomMerge, r.change_id);
  }
  for (const SplitRecord& r : splits_) db_.RunScript(sql::kMergeDeleteSplit, r.change_id);
  auto id = [ids](int32_t k) {
    SG3D_CHECK(k >= 0 && static_cast<size_t>(k) < ids->size(),
               "a merge or split carried to a node that was not written");
    return (*ids)[k];
  };
  std::unique_ptr<RaycastScene> scene;  // built only for a split to make again
  for (const Replay& p : replays_) {
    if (!p.split) {
      ApplyMerge(db_, {node_type_, id(p.node), id(p.other),
                       merges_.at(p.record).changed_by + " (carried over)"});
      ++counts_.merges;
      continue;
    }
    SG3D_CHECK(object && mesh_ && static_cast<size_t>(p.other) == ids->size(),
               "a split carried out of order");
    const SplitRecord& record = splits_.at(p.record);
    if (!scene) scene = std::make_unique<RaycastScene>(*mesh_);
    ids->push_back(ApplySplit(db_, *mesh_, *scene,
                              {id(p.node), p.faces, record.cls, record.changed_by + " (carried over)"})
                       .second);
    ++counts_.splits;
  }
  // The verdicts and classes of split-off pieces, now that they are written.
  for (const auto& [k, e] : carried_) {
    if (k < nodes_) continue;
    const auto p = std::find_if(replays_.begin(), replays_.end(),
                                [k = k](const Replay& r) { return r.split && r.other == k; });
    SG3D_CHECK(p != replays_.end(), "a carried edit of a split piece that was not made");
    if (e->cls) db_.RunScript(sql::kCarryClass, ids->at(k), *e->cls);
    Record(k, ids->at(k), splits_.at(p->record).cls);
  }
  return counts_;
}

}  // namespace sg3d::edits
