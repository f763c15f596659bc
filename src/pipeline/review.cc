#include "pipeline/review.h"

#include <algorithm>

#include "db/mesh_store.h"
#include "db/readers.h"
#include "db/stage_scope.h"
#include "edits/edit.h"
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
  o.attributes = AttributesOptions::FromJson(*attributes);
  if (relations) o.relations = RelationsOptions::FromJson(*relations);
  RunBuild(db, o, report);
}

// `change` (a merge, split or undo of one) and the reruns, in one transaction.
template <typename Change>
auto WithRefresh(db::Database& db, const std::function<void(const std::string&)>& report,
                 Change change) {
  db::Transaction txn(db);
  auto result = change();
  Refresh(db, report);
  txn.Commit();
  return result;
}

}  // namespace

int64_t MergeNodes(db::Database& db, const edits::Merge& merge,
                   const std::function<void(const std::string&)>& report) {
  return WithRefresh(db, report, [&] { return edits::ApplyMerge(db, merge); });
}

std::pair<int64_t, int64_t> SplitObject(db::Database& db, const edits::Split& split,
                                        const std::function<void(const std::string&)>& report) {
  return WithRefresh(db, report, [&] {
    const Mesh mesh = db::ReadMesh(db);
    const RaycastScene scene(mesh);
    return edits::ApplySplit(db, mesh, scene, split);
  });
}

std::pair<int64_t, int64_t> ReshapeObject(db::Database& db, const edits::Reshape& reshape,
                                          const std::function<void(const std::string&)>& report) {
  return WithRefresh(db, report, [&] {
    const Mesh mesh = db::ReadMesh(db);
    const RaycastScene scene(mesh);
    return edits::ApplyReshape(db, mesh, scene, reshape);
  });
}

std::pair<int64_t, int64_t> DrawMask(db::Database& db, edits::Reshape reshape,
                                     const Pose& world_from_camera, const PinholeModel& model,
                                     const std::vector<uint8_t>& mask,
                                     const std::function<void(const std::string&)>& report) {
  if (std::none_of(mask.begin(), mask.end(), [](uint8_t v) { return v != 0; })) {
    Fail(reshape.object ? "mask: object " + std::to_string(reshape.object) : std::string("add"),
         ": the mask is empty (to say the object is not there, reject it)");
  }
  return WithRefresh(db, report, [&] {
    const Mesh mesh = db::ReadMesh(db);
    const RaycastScene scene(mesh);
    std::vector<char> held(mesh.NumFaces(), 0);
    for (uint32_t f : edits::ObjectFaces(db, reshape.object)) {
      if (f < held.size()) held[f] = 1;
    }
    const edits::MaskFaces faces =
        edits::FacesOfMask(mesh, scene, world_from_camera, model, mask, held);
    reshape.add = faces.add;
    reshape.remove = faces.remove;
    return edits::ApplyReshape(db, mesh, scene, reshape);
  });
}

std::pair<std::string, int64_t> UndoChange(db::Database& db, int64_t change_id,
                                           const std::string& changed_by,
                                           const std::function<void(const std::string&)>& report) {
  const std::string column = edits::ChangeColumn(db, change_id);
  if (column == "split") {
    return WithRefresh(db, report, [&] {
      return std::pair<std::string, int64_t>("object", edits::UndoSplit(db, change_id, changed_by));
    });
  }
  if (column == "mask" || column == "add") {
    return WithRefresh(db, report, [&] {
      return std::pair<std::string, int64_t>("object",
                                             edits::UndoReshape(db, change_id, changed_by));
    });
  }
  if (column != "merge") return edits::UndoEdit(db, change_id, changed_by);
  const edits::MergeChange merge = *edits::ReadMergeChange(db, change_id);
  return WithRefresh(db, report, [&] {
    if (!merge.undo) return edits::UndoMerge(db, change_id, changed_by);
    edits::ApplyMerge(db, {merge.node_type, merge.kept, merge.merged, changed_by});  // merge again
    return std::pair<std::string, int64_t>(merge.node_type, merge.kept);
  });
}

}  // namespace sg3d
