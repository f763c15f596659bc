#include "pipeline/review.h"

#include <nlohmann/json.hpp>

#include "db/edit.h"
#include "db/mesh_store.h"
#include "db/stage_scope.h"
#include "pipeline/build.h"
#include "util/error.h"

namespace sg3d {

namespace {

// Runs attributes (and relations) again where their outputs are current, with their recorded
// options, inside the caller's transaction.
void Refresh(db::Database& db, const std::function<void(const std::string&)>& report) {
  const std::optional<std::string> attributes = db::CurrentStageParameters(db, "attributes");
  if (!attributes) return;
  const std::optional<std::string> relations = db::CurrentStageParameters(db, "relations");
  BuildOptions o;
  o.from = "attributes";
  o.until = relations ? "relations" : "attributes";
  const nlohmann::json a = nlohmann::json::parse(*attributes, nullptr, false);
  if (a.is_object() && a.contains("voxel_size") && a["voxel_size"].is_number()) {
    o.attributes.voxel_size = a["voxel_size"];
  }
  if (relations) {
    const nlohmann::json r = nlohmann::json::parse(*relations, nullptr, false);
    if (r.is_object() && r.contains("surface_distance") && r["surface_distance"].is_boolean()) {
      o.relations.surface_distance = r["surface_distance"];
    }
  }
  RunBuild(db, o, report);
}

}  // namespace

int64_t MergeNodes(db::Database& db, const db::Merge& merge,
                   const std::function<void(const std::string&)>& report) {
  db::Transaction txn(db);
  const int64_t change = db::ApplyMerge(db, merge);
  Refresh(db, report);
  txn.Commit();
  return change;
}

std::pair<int64_t, int64_t> SplitObject(db::Database& db, const Split& split,
                                        const std::function<void(const std::string&)>& report) {
  db::Transaction txn(db);
  const Mesh mesh = db::ReadMesh(db);
  const RaycastScene scene(mesh);
  const auto made = ApplySplit(db, mesh, scene, split);
  Refresh(db, report);
  txn.Commit();
  return made;
}

std::pair<std::string, int64_t> UndoChange(db::Database& db, int64_t change_id,
                                           const std::string& changed_by,
                                           const std::function<void(const std::string&)>& report) {
  const std::optional<db::MergeChange> merge = db::ReadMergeChange(db, change_id);
  if (!merge && db::ChangeColumn(db, change_id) == "split") {
    db::Transaction txn(db);
    const int64_t object = UndoSplit(db, change_id, changed_by);
    Refresh(db, report);
    txn.Commit();
    return {"object", object};
  }
  if (!merge) return db::UndoEdit(db, change_id, changed_by);
  db::Transaction txn(db);
  std::pair<std::string, int64_t> node{merge->node_type, merge->kept};
  if (merge->undo) {
    db::ApplyMerge(db, {merge->node_type, merge->kept, merge->merged, changed_by});
  } else {
    node = db::UndoMerge(db, change_id, changed_by);
  }
  Refresh(db, report);
  txn.Commit();
  return node;
}

}  // namespace sg3d
