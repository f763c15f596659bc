#include "edits/reshape.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "db/readers.h"
#include "edits/edit.h"
#include "edits/merge.h"
#include "edits/split.h"
#include "sql/reshape_sql.h"
#include "util/error.h"
#include "util/majority.h"
#include "util/rle.h"

namespace sg3d::edits {

using nlohmann::json;

MaskFaces FacesOfMask(const Mesh& mesh, const RaycastScene& scene, const Pose& world_from_camera,
                      const PinholeModel& model, const std::vector<uint8_t>& mask,
                      const std::vector<char>& held) {
  const int w = model.width(), h = model.height();
  SG3D_CHECK(mask.size() == static_cast<size_t>(w) * h, "mask of ", mask.size(),
             " pixels for a view of ", w, " × ", h);
  SG3D_CHECK(held.size() == mesh.NumFaces(), "held faces of another mesh");
  std::vector<RayHit> hits(mask.size());
  scene.FirstHitsImage(world_from_camera, model, hits.data());
  // Per face the view's pixel centres hit: (pixels, of them drawn).
  std::map<uint32_t, std::pair<int, int>> seen;
  for (size_t p = 0; p < hits.size(); ++p) {
    if (hits[p].face == kInvalidFace) continue;
    auto& [n, drawn] = seen[hits[p].face];
    ++n, drawn += mask[p] != 0;
  }
  MaskFaces out;
  auto decide = [&](uint32_t f, bool drawn) {
    if (drawn && !held[f]) out.add.push_back(f);
    if (!drawn && held[f]) out.remove.push_back(f);
  };
  for (const auto& [f, counts] : seen) decide(f, 2 * counts.second >= counts.first);
  // Faces no pixel centre hits: by the pixel their centroid falls in, when nothing stands in
  // front of it there.
  for (uint32_t f = 0; f < mesh.NumFaces(); ++f) {
    if (seen.count(f)) continue;
    const Eigen::Vector3d c = world_from_camera.ToCamera(mesh.FaceCentroid(f));
    Eigen::Vector2d px;
    if (c.z() <= 0 || !model.Project(c, &px)) continue;
    const int x = static_cast<int>(px.x()), y = static_cast<int>(px.y());
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    const size_t p = static_cast<size_t>(y) * w + x;
    const double range = c.norm();
    if (hits[p].face == kInvalidFace || range > hits[p].t + std::max(0.02, 0.01 * hits[p].t)) {
      continue;
    }
    decide(f, mask[p] != 0);
  }
  std::sort(out.add.begin(), out.add.end());
  std::sort(out.remove.begin(), out.remove.end());
  return out;
}

std::vector<uint32_t> ObjectFaces(db::Database& db, int64_t object) {
  std::vector<uint32_t> out;
  db::Statement f = db.Prepare(sql::kReshapeFacesOf);
  f.BindAll(object);
  while (f.Step()) out.push_back(static_cast<uint32_t>(f.Int(0)));
  return out;
}

namespace {

std::vector<int64_t> Ids(const json& a) {
  std::vector<int64_t> out;
  for (const json& v : a) out.push_back(v.get<int64_t>());
  return out;
}

// The 'project' instances of `objects` cast again in every camera that sees one of `changed`
// (a ray from the camera's centre reaches the face's centroid first), from the pose the project
// stage used: each object's mask is the pixels whose first hit is one of its faces.
void Recast(db::Database& db, const Mesh& mesh, const RaycastScene& scene,
            const std::vector<int64_t>& objects, const std::vector<uint32_t>& changed) {
  std::vector<int> face_label(mesh.NumFaces(), -1);
  for (size_t k = 0; k < objects.size(); ++k) {
    for (uint32_t f : ObjectFaces(db, objects[k])) {
      if (f < face_label.size()) face_label[f] = static_cast<int>(k);
    }
  }
  db::Statement clear = db.Prepare(sql::kReshapeProjectInstances);
  db::Statement insert = db.Prepare(sql::kReshapeInsertInstance);
  for (const db::PanoramaRow& cam : db::ReadCameraImages(db)) {
    const Pose pose = cam.refined ? *cam.refined : cam.world_from_camera;
    std::vector<Ray> rays(changed.size());
    for (size_t i = 0; i < changed.size(); ++i) {
      rays[i].origin = pose.position.cast<float>();
      rays[i].direction = (mesh.FaceCentroid(changed[i]) - pose.position).cast<float>();
      rays[i].tfar = 1.001f;  // t = 1 at the centroid
    }
    const std::vector<RayHit> hits = scene.FirstHits(rays);
    bool sees = false;
    for (size_t i = 0; i < hits.size() && !sees; ++i) {
      sees = hits[i].face == changed[i] || hits[i].t >= 0.999f;
    }
    if (!sees) continue;
    const std::vector<uint32_t> labels = scene.LabelImage(pose, cam.Model(), face_label);
    const std::map<uint32_t, Rle> masks = EncodeLabels(labels.data(), cam.height, cam.width);
    for (size_t k = 0; k < objects.size(); ++k) {
      clear.Run(objects[k], cam.id);
      const auto it = masks.find(static_cast<uint32_t>(k + 1));
      if (it == masks.end()) continue;
      const Rle& rle = it->second;
      int x, y, w, h;
      rle.BoundingBox(&x, &y, &w, &h);
      insert.Run(cam.id, static_cast<int64_t>(rle.Area()), x, y, w, h, RleToString(rle),
                 objects[k]);
    }
  }
}

}  // namespace

std::pair<int64_t, int64_t> ApplyReshape(db::Database& db, const Mesh& mesh,
                                         const RaycastScene& scene, const Reshape& r) {
  db::Transaction txn(db);
  const bool added = r.object == 0;
  const std::string what = added ? "add: a new object" : "mask: object " + std::to_string(r.object);
  std::string cls = r.cls;
  if (!added) {
    db::Statement o = db.Prepare(sql::kReshapeObject);
    o.BindAll(r.object);
    if (!o.Step()) Fail("mask: no object ", r.object);
    cls = o.Text(0);
  } else {
    if (cls.empty()) Fail(what, ": no class given");
    db::Statement c = db.Prepare(sql::kReshapeClassExists);
    c.BindAll(cls);
    if (!c.Step()) Fail(what, ": '", cls, "' is not a COCO class");
  }
  std::set<int64_t> held;
  if (!added) {
    for (uint32_t f : ObjectFaces(db, r.object)) held.insert(f);
  }
  const int64_t n = static_cast<int64_t>(mesh.NumFaces());
  std::set<int64_t> add, remove;
  for (int64_t f : r.add) {
    if (f < 0 || f >= n) Fail(what, ": face ", f, " is not one of the mesh's ", n);
    if (!held.count(f)) add.insert(f);
  }
  for (int64_t f : r.remove) {
    if (!held.count(f)) Fail(what, ": face ", f, " to remove is not the object's");
    if (add.count(f)) Fail(what, ": face ", f, " both added and removed");
    remove.insert(f);
  }
  if (add.empty() && remove.empty()) {
    Fail(what, added ? ": the mask covers no face of the mesh" : ": the mask changes no face");
  }
  if (!added && remove.size() == held.size() && add.empty()) {
    Fail(what, ": the mask leaves it no face (reject it instead)");
  }
  // Who holds the added faces now, and whether any of them would lose every face.
  std::map<int64_t, size_t> losing;  // object → faces it loses
  json faces = json::array();        // [face, its object before (null: none)]
  {
    db::Statement owner = db.Prepare(sql::kReshapeFaceOwner);
    for (int64_t f : add) {
      owner.BindAll(f);
      if (owner.Step() && !owner.IsNull(0)) {
        ++losing[owner.Int(0)];
        faces.push_back({f, owner.Int(0)});
      } else {
        faces.push_back({f, nullptr});
      }
      owner.Reset();
    }
    for (int64_t f : remove) faces.push_back({f, r.object});
    db::Statement count = db.Prepare(sql::kReshapeFaceCount);
    for (const auto& [o, k] : losing) {
      count.BindAll(o);
      SG3D_CHECK(count.Step(), "no face count");
      if (count.Int(0) == static_cast<int64_t>(k)) {
        Fail(what, ": the mask takes every face of object ", o, " (merge the two instead)");
      }
      count.Reset();
    }
  }
  std::vector<int64_t> objects;  // existing ones whose faces change, the object first
  if (!added) objects.push_back(r.object);
  for (const auto& [o, k] : losing) objects.push_back(o);

  json snapshot;
  snapshot["faces"] = faces;
  snapshot["held"] = std::vector<int64_t>(held.begin(), held.end());
  snapshot["add"] = std::vector<int64_t>(add.begin(), add.end());
  snapshot["remove"] = std::vector<int64_t>(remove.begin(), remove.end());
  snapshot["class"] = cls;
  snapshot["instances"] = json::parse(InstanceSnapshot(db, objects));
  snapshot["objects"] = json::array();
  {
    db::Statement m = db.Prepare(sql::kReshapeMeasures);
    for (int64_t o : objects) {
      m.BindAll(o);
      SG3D_CHECK(m.Step(), "no measures of object ", o);
      snapshot["objects"].push_back(json::parse(m.Text(0)));
      m.Reset();
    }
  }

  const int64_t id = added ? FirstUnusedId(db, "object") : r.object;
  if (added) {
    db.RunScript(sql::kReshapeInsertObject, id, cls);
    objects.insert(objects.begin(), id);
  }
  {
    db::Statement set = db.Prepare(sql::kReshapeSetFace);
    for (int64_t f : add) set.Run(f, id);
    for (int64_t f : remove) set.Run(f, std::nullopt);
  }
  for (int64_t o : objects) UpdateObjectMeasures(db, mesh, o, ObjectFaces(db, o));
  std::vector<uint32_t> changed;
  for (int64_t f : add) changed.push_back(static_cast<uint32_t>(f));
  for (int64_t f : remove) changed.push_back(static_cast<uint32_t>(f));
  Recast(db, mesh, scene, objects, changed);
  if (added) db.RunScript(sql::kReshapeCountViews, id);

  const int64_t after = static_cast<int64_t>(held.size() + add.size() - remove.size());
  db.RunScript(sql::kReshapeRecordChange, id, added ? "add" : "mask",
               added ? std::optional<int64_t>() : std::optional<int64_t>(held.size()), after,
               r.changed_by);
  const int64_t change = db.LastInsertRowId();
  db.RunScript(sql::kReshapeInsertReshape, change, id, added ? 1 : 0, json(objects).dump(),
               snapshot.dump());
  txn.Commit();
  return {change, id};
}

int64_t UndoReshape(db::Database& db, int64_t change_id, const std::string& changed_by) {
  db::Transaction txn(db);
  db::Statement u = db.Prepare(sql::kReshapeIsUndo);
  u.BindAll(change_id);
  if (u.Step() && u.Int(0)) {
    Fail("undo: change ", change_id, " undid a drawn mask: draw it again");
  }
  u.Reset();
  db::Statement s = db.Prepare(sql::kReshapeInForce);
  s.BindAll(change_id);
  if (!s.Step()) {
    Fail("undo: drawn mask ", change_id,
         " is no longer in force (it was undone, or a rerun rebuilt its objects: undo the change "
         "that carried it over)");
  }
  const int64_t object = s.Int(0);
  const bool added = s.Int(1) != 0;
  const std::string snapshot = s.Text(3), column = s.Text(4);
  if (s.Int(5) > 0) {
    Fail("undo: an object drawn mask ", change_id,
         " changed is gone: a rerun is replacing the objects, or a merge took it (undo that "
         "first)");
  }
  if (s.Int(6) != change_id) {
    Fail("undo: a later merge, split or drawn mask (change ", s.Int(6),
         ") involves an object of change ", change_id, ": undo that first");
  }
  s.Reset();
  db.RunScript(sql::kReshapeRestore, snapshot,
               added ? std::optional<int64_t>(object) : std::optional<int64_t>());
  RestoreSnapshotRows(db, snapshot);
  db.RunScript(sql::kReshapeDeleteReshape, change_id);
  db.RunScript(sql::kReshapeRecordChange, object, column, change_id, std::nullopt, changed_by);
  txn.Commit();
  return object;
}

std::vector<ReshapeRecord> ReadReshapes(db::Database& db) {
  std::vector<ReshapeRecord> out;
  db::Statement s = db.Prepare(sql::kReshapeRecords);
  while (s.Step()) {
    const json j = json::parse(s.Text(3), nullptr, false);
    SG3D_CHECK(!j.is_discarded() && j.contains("held") && j.contains("add") &&
                   j.contains("remove") && j.contains("class"),
               "reshape ", s.Int(0), ": snapshot without face sets or class");
    out.push_back({s.Int(0), s.Int(4), s.Text(1), s.Int(2) != 0, j["class"].get<std::string>(),
                   Ids(j["held"]), Ids(j["add"]), Ids(j["remove"])});
  }
  return out;
}

ReshapeCarrier::ReshapeCarrier(db::Database& db) : db_(db), records_(ReadReshapes(db)) {
  db::Statement s = db.Prepare(sql::kReshapeManualFaces);
  while (s.Step()) manual_faces_.emplace_back(s.Int(0), s.Int(1));
}

size_t ReshapeCarrier::Finish(const Mesh& mesh) {
  if (manual_faces_.empty() && records_.empty()) return 0;
  const RaycastScene scene(mesh);
  const int64_t n = static_cast<int64_t>(mesh.NumFaces());
  auto owners = [&] {
    std::vector<int64_t> owner(mesh.NumFaces(), 0);
    db::Statement s = db_.Prepare(sql::kReshapeFaceObjects);
    while (s.Step()) {
      if (s.Int(0) >= 0 && s.Int(0) < n) owner[s.Int(0)] = s.Int(1);
    }
    return owner;
  };
  // Added objects keep their faces.
  if (!manual_faces_.empty()) {
    const std::vector<int64_t> owner = owners();
    std::set<int64_t> manual, losing;
    std::vector<uint32_t> faces;
    db::Statement set = db_.Prepare(sql::kReshapeSetFace);
    for (const auto& [f, o] : manual_faces_) {
      if (f < 0 || f >= n) continue;
      manual.insert(o);
      faces.push_back(static_cast<uint32_t>(f));
      if (owner[f] == o) continue;
      if (owner[f] != 0) losing.insert(owner[f]);
      set.Run(f, o);
    }
    std::vector<int64_t> objects(manual.begin(), manual.end());
    for (int64_t o : losing) {
      const std::vector<uint32_t> left = ObjectFaces(db_, o);
      if (left.empty()) {
        db_.RunScript(sql::kReshapeDeleteEmptied, o);
        continue;
      }
      UpdateObjectMeasures(db_, mesh, o, left);
      objects.push_back(o);
    }
    for (int64_t o : manual) UpdateObjectMeasures(db_, mesh, o, ObjectFaces(db_, o));
    Recast(db_, mesh, scene, objects, faces);
  }
  // Drawn masks of the objects the rerun replaced, on the new ones that are the same things.
  size_t made = 0;
  db::Statement exists = db_.Prepare(sql::kReshapeObjectExists);
  for (const ReshapeRecord& r : records_) {
    exists.BindAll(r.object);
    const bool there = exists.Step();
    exists.Reset();
    if (r.added && there) {
      db_.RunScript(sql::kReshapeRebaseAdded, r.change_id);
      continue;
    }
    if (r.added) {  // gone with a re-ingest of the same mesh: made again from its faces
      db_.RunScript(sql::kReshapeDeleteReshape, r.change_id);
      Reshape again;
      again.cls = r.cls;
      again.add = r.add;
      again.changed_by = r.changed_by + " (carried over)";
      try {
        ApplyReshape(db_, mesh, scene, again);
        ++made;
      } catch (const Error&) {
        // Its faces are now all another object's: dropped, as a mask that matches nothing.
      }
      continue;
    }
    if (there) continue;
    const std::vector<int64_t> owner = owners();
    std::map<int64_t, int32_t> index;
    std::vector<int64_t> id_of;
    std::vector<int32_t> member(mesh.NumFaces(), -1);
    for (size_t f = 0; f < owner.size(); ++f) {
      if (!owner[f]) continue;
      auto [it, fresh] = index.emplace(owner[f], static_cast<int32_t>(id_of.size()));
      if (fresh) id_of.push_back(owner[f]);
      member[f] = it->second;
    }
    SameThings same(member);
    for (int64_t f : r.faces) same.Add(0, f);
    const auto match = same.Matches();
    db_.RunScript(sql::kReshapeDeleteReshape, r.change_id);
    if (!match.count(0)) continue;
    Reshape again;
    again.object = id_of[match.at(0)];
    again.add = r.add;
    for (int64_t f : r.remove) {
      if (f >= 0 && f < n && owner[f] == again.object) again.remove.push_back(f);
    }
    again.changed_by = r.changed_by + " (carried over)";
    try {
      ApplyReshape(db_, mesh, scene, again);
      ++made;
    } catch (const Error&) {
      // Nothing left to change on the new object (it already has the drawn faces), or the mask
      // would take every face of another: the mask is dropped, as a merge that matches nothing.
    }
  }
  return made;
}

}  // namespace sg3d::edits
