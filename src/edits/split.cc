#include "edits/split.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "edits/edit.h"
#include "edits/merge.h"
#include "db/readers.h"
#include "sql/split_sql.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d::edits {

void UpdateObjectMeasures(db::Database& db, const Mesh& mesh, int64_t id,
                          const std::vector<uint32_t>& faces) {
  const Mesh::Extent e = mesh.FaceSetExtent(faces);
  const Eigen::Vector3d c = e.box.center(), s = e.box.sizes();
  db.RunScript(sql::kSplitUpdateMeasures, id, c.x(), c.y(), c.z(), s.x(), s.y(), s.z(), e.area);
}

std::pair<int64_t, int64_t> ApplySplit(db::Database& db, const Mesh& mesh,
                                       const RaycastScene& scene, const Split& split) {
  db::Transaction txn(db);
  const std::string what = "split: object " + std::to_string(split.object);
  db::Statement o = db.Prepare(sql::kSplitObject);
  o.BindAll(split.object);
  if (!o.Step()) Fail("split: no object ", split.object);
  const std::string cls = split.cls.empty() ? o.Text(0) : split.cls;
  o.Reset();
  if (!split.cls.empty()) {
    db::Statement c = db.Prepare(sql::kSplitClassExists);
    c.BindAll(cls);
    if (!c.Step()) Fail(what, ": '", cls, "' is not a COCO class");
  }
  std::set<int64_t> held;
  {
    db::Statement f = db.Prepare(sql::kSplitFacesOf);
    f.BindAll(split.object);
    while (f.Step()) held.insert(f.Int(0));
  }
  const std::set<int64_t> taken(split.faces.begin(), split.faces.end());
  if (taken.empty()) Fail(what, ": no faces to split off");
  for (int64_t f : taken) {
    if (!held.count(f)) Fail(what, ": face ", f, " is not the object's");
  }
  if (taken.size() == held.size()) {
    Fail(what, ": those are all its ", held.size(), " faces (relabel it instead)");
  }
  db::Statement snap = db.Prepare(sql::kSplitSnapshot);
  snap.BindAll(split.object, InstanceSnapshot(db, {split.object}));
  SG3D_CHECK(snap.Step(), "no snapshot");
  nlohmann::json snapshot = nlohmann::json::parse(snap.Text(0));
  snap.Reset();
  snapshot["split_faces"] = std::vector<int64_t>(taken.begin(), taken.end());
  snapshot["class"] = cls;

  // The new object and the faces.
  const int64_t id = FirstUnusedId(db, "object");
  db.RunScript(sql::kSplitInsertObject, split.object, id, cls);
  std::vector<uint32_t> kept, moved;
  db::Statement move = db.Prepare(sql::kSplitMoveFace);
  for (int64_t f : held) {
    if (taken.count(f)) {
      move.Run(f, id);
      moved.push_back(static_cast<uint32_t>(f));
    } else {
      kept.push_back(static_cast<uint32_t>(f));
    }
  }
  UpdateObjectMeasures(db, mesh, split.object, kept);
  UpdateObjectMeasures(db, mesh, id, moved);

  // The instances: the pixels that see a split face, from the pose the project stage used.
  std::map<int64_t, Pose> pose;
  std::map<int64_t, CameraModel> model;
  for (const db::PanoramaRow& p : db::ReadCameraImages(db)) {
    pose[p.id] = p.refined ? *p.refined : p.world_from_camera;
    model.emplace(p.id, p.Model());
  }
  std::vector<int> face_label(mesh.NumFaces(), -1);
  for (uint32_t f : moved) face_label[f] = 0;
  struct Instance {
    int64_t id, camera;
    std::string stage;
    std::optional<double> score;
    std::string rle;
    int width, height;
  };
  std::vector<Instance> instances;
  {
    db::Statement s = db.Prepare(sql::kSplitInstances);
    s.BindAll(split.object);
    while (s.Step()) {
      instances.push_back({s.Int(0), s.Int(1), s.Text(2), s.OptDouble(3), s.Text(4),
                           static_cast<int>(s.Int(5)), static_cast<int>(s.Int(6))});
    }
  }
  std::map<int64_t, std::vector<uint32_t>> seen;  // per camera: 1 where a split face shows
  db::Statement update = db.Prepare(sql::kSplitUpdateInstance);
  db::Statement remove = db.Prepare(sql::kSplitDeleteInstance);
  db::Statement insert = db.Prepare(sql::kSplitInsertInstance);
  for (const Instance& i : instances) {
    auto it = seen.find(i.camera);
    if (it == seen.end()) {
      SG3D_CHECK(pose.count(i.camera), "instance ", i.id, " of an unknown camera");
      it = seen.emplace(i.camera, scene.LabelImage(pose[i.camera], model.at(i.camera), face_label))
               .first;
    }
    std::vector<uint8_t> stay = DecodeMask(RleFromString(i.rle, i.height, i.width));
    std::vector<uint8_t> go(stay.size(), 0);
    bool any = false;
    for (size_t p = 0; p < stay.size(); ++p) {
      if (stay[p] && it->second[p] == 1) go[p] = 1, stay[p] = 0, any = true;
    }
    if (!any) continue;
    const Rle a = EncodeMask(stay.data(), i.height, i.width);
    const Rle b = EncodeMask(go.data(), i.height, i.width);
    int x, y, w, h;
    if (a.Area() == 0) {
      remove.Run(i.id);
    } else {
      a.BoundingBox(&x, &y, &w, &h);
      update.Run(i.id, static_cast<int64_t>(a.Area()), x, y, w, h, RleToString(a));
    }
    b.BoundingBox(&x, &y, &w, &h);
    insert.Run(i.camera, i.stage, cls, i.score, static_cast<int64_t>(b.Area()), x, y, w, h,
               RleToString(b), id);
  }
  db.RunScript(sql::kSplitRecordChange, split.object, std::nullopt, id, split.changed_by);
  const int64_t change = db.LastInsertRowId();
  db.RunScript(sql::kSplitInsertSplit, change, split.object, id, snapshot.dump());
  txn.Commit();
  return {change, id};
}

int64_t UndoSplit(db::Database& db, int64_t change_id, const std::string& changed_by) {
  db::Transaction txn(db);
  db::Statement u = db.Prepare(sql::kSplitIsUndo);
  u.BindAll(change_id);
  if (u.Step() && u.Int(0)) {
    Fail("undo: change ", change_id, " undid a split: split the faces off again (sg3d split)");
  }
  u.Reset();
  db::Statement s = db.Prepare(sql::kSplitInForce);
  s.BindAll(change_id);
  if (!s.Step()) {
    Fail("undo: split ", change_id,
         " is no longer in force (it was undone, or a rerun rebuilt its objects: undo the change "
         "that carried it over)");
  }
  const int64_t object = s.Int(0), made = s.Int(1);
  const std::string snapshot = s.Text(2);
  if (!s.Int(3) || !s.Int(4)) {
    Fail("undo: object ", s.Int(3) ? made : object, " of split ", change_id,
         " is gone: a rerun is replacing the objects, or a merge took it (undo that first)");
  }
  if (s.Int(5) != change_id) {
    Fail("undo: a later merge or split (change ", s.Int(5), ") involves object ", object, " or ",
         made, ": undo that first");
  }
  s.Reset();
  db.RunScript(sql::kSplitRestore, snapshot, object, made);
  RestoreSnapshotRows(db, snapshot);
  db.RunScript(sql::kSplitDeleteSplit, change_id);
  db.RunScript(sql::kSplitRecordChange, object, made, std::nullopt, changed_by);
  txn.Commit();
  return object;
}

}  // namespace sg3d::edits
