#include "eval/eval.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "db/mesh_store.h"
#include "db/readers.h"
#include "db/stage_scope.h"
#include "raycast/raycast_scene.h"
#include "sql/eval_sql.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {

double RleIoU(const Rle& a, const Rle& b) {
  // Walk both run lists at once; count pixels where both are 1.
  uint64_t inter = 0;
  size_t i = 0, j = 0;
  uint64_t ai = a.counts.empty() ? 0 : a.counts[0], bj = b.counts.empty() ? 0 : b.counts[0];
  bool va = false, vb = false;
  while (i < a.counts.size() && j < b.counts.size()) {
    const uint64_t step = std::min(ai, bj);
    if (va && vb) inter += step;
    ai -= step;
    bj -= step;
    while (ai == 0 && i < a.counts.size()) {
      if (++i < a.counts.size()) ai = a.counts[i];
      va = !va;
    }
    while (bj == 0 && j < b.counts.size()) {
      if (++j < b.counts.size()) bj = b.counts[j];
      vb = !vb;
    }
  }
  const uint64_t uni = a.Area() + b.Area() - inter;
  return uni ? static_cast<double>(inter) / uni : 0.0;
}

double FaceSetIoU(const std::vector<uint32_t>& a, const std::vector<uint32_t>& b,
                  const std::vector<double>& area) {
  double inter = 0, total = 0;
  for (size_t i = 0, j = 0; i < a.size() || j < b.size();) {
    if (j == b.size() || (i < a.size() && a[i] < b[j])) {
      total += area.at(a[i++]);
    } else if (i == a.size() || b[j] < a[i]) {
      total += area.at(b[j++]);
    } else {
      inter += area.at(a[i]);
      total += area.at(a[i]);
      ++i;
      ++j;
    }
  }
  return total > 0 ? inter / total : 0.0;
}

namespace {

// Fails unless the database holds an ingested building.
void RequireBuilding(db::Database& db) {
  db::ReadBuilding(db);
}

struct Masks {
  std::vector<EvalImage> images;
  std::vector<std::vector<Rle>> gt, dt;
};

// The classes a truth's annotation can hold (`sg3d truth` from a dataset with fewer classes
// than COCO records them); empty: all.
std::set<std::string> TruthClasses(db::Database& gt) {
  std::set<std::string> classes;
  db::Statement s = gt.Prepare(sql::kEvalTruthParameters);
  if (s.Step() && !s.IsNull(0)) {
    const auto j = nlohmann::json::parse(s.Text(0), nullptr, false);
    if (j.is_object() && j.contains("classes") && j["classes"].is_array()) {
      for (const auto& c : j["classes"]) {
        if (c.is_string()) classes.insert(c.get<std::string>());
      }
    }
  }
  return classes;
}

bool Scored(const std::set<std::string>& classes, const std::string& cls) {
  return classes.empty() || classes.count(cls) > 0;
}

// The ids of the objects people accepted (EvalOptions::accepted_only).
std::set<int64_t> AcceptedObjects(db::Database& db) {
  if (db.SchemaVersion() < 7) {
    Fail(db.path(), ": --accepted-only: schema ", db.SchemaVersion(),
         " has no verdicts (object.review came with schema 7: open it with this sg3d once)");
  }
  std::set<int64_t> ids;
  db::Statement s = db.Prepare(sql::kEvalAcceptedObjects);
  while (s.Step()) ids.insert(s.Int(0));
  return ids;
}

// `accepted`: when given, only instances of these objects count.
CocoResult EvaluatePanoramas(db::Database& gt, db::Database& pred, const std::string& stage,
                             const std::set<std::string>& classes,
                             const std::optional<std::set<int64_t>>& accepted) {
  Masks m;
  std::map<std::string, db::PanoramaRow> pred_by_name;
  for (db::PanoramaRow& p : db::ReadCameraImages(pred)) pred_by_name[p.name] = std::move(p);
  std::set<std::string> framed;
  {
    db::Statement f = pred.Prepare(sql::kEvalFramedCameras);
    while (f.Step()) framed.insert(f.Text(0));
  }
  db::InstanceReader gt_instances(gt), pred_instances(pred);
  for (const db::PanoramaRow& cam : db::ReadCameraImages(gt)) {
    // Images the build left out (frame --image-stride) are no misses: they are not scored.
    // A prediction without frames at all (a ground truth, instances by hand) scores every one.
    if (!framed.empty() && !framed.count(cam.name)) continue;
    EvalImage im;
    std::vector<Rle> g, d;
    for (db::InstanceRow& i : gt_instances.Of(cam, "ground_truth")) {
      im.gts.push_back({i.cls});
      g.push_back(std::move(i.mask));
    }
    auto it = pred_by_name.find(cam.name);
    if (it != pred_by_name.end()) {
      const db::PanoramaRow& p = it->second;
      if (p.width != cam.width || p.height != cam.height) {
        Fail(pred.path(), ": camera '", cam.name, "' is ", p.width, "x", p.height,
             ", the ground truth's is ", cam.width, "x", cam.height);
      }
      for (db::InstanceRow& i : pred_instances.Of(p, stage)) {
        if (!Scored(classes, i.cls)) continue;
        if (accepted && !(i.object_id && accepted->count(*i.object_id))) continue;
        im.dts.push_back({i.cls, i.score.value_or(1.0)});
        d.push_back(std::move(i.mask));
      }
    }
    m.images.push_back(std::move(im));
    m.gt.push_back(std::move(g));
    m.dt.push_back(std::move(d));
  }
  return EvaluateCoco(
      m.images, [&](size_t im, size_t d, size_t g) { return RleIoU(m.dt[im][d], m.gt[im][g]); });
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n == 0 ? 0.0 : n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::optional<PoseEval> EvaluatePoses(db::Database& gt, db::Database& pred) {
  std::map<std::string, Pose> truth;
  for (const db::PanoramaRow& p : db::ReadCameraImages(gt)) truth[p.name] = p.world_from_camera;
  std::vector<double> reg_deg, ref_deg, reg_m, ref_m;
  PoseEval e;
  auto deg = [](const Pose& a, const Pose& b) {
    return a.rotation.normalized().angularDistance(b.rotation.normalized()) * 180.0 / M_PI;
  };
  for (const db::PanoramaRow& p : db::ReadCameraImages(pred)) {
    auto it = truth.find(p.name);
    if (!p.refined || it == truth.end()) continue;
    reg_deg.push_back(deg(p.world_from_camera, it->second));
    ref_deg.push_back(deg(*p.refined, it->second));
    reg_m.push_back((p.world_from_camera.position - it->second.position).norm());
    ref_m.push_back((p.refined->position - it->second.position).norm());
    e.improved += ref_deg.back() < reg_deg.back();
  }
  if (reg_deg.empty()) return std::nullopt;
  e.cameras = reg_deg.size();
  e.registered_deg = Median(reg_deg);
  e.refined_deg = Median(ref_deg);
  e.registered_m = Median(reg_m);
  e.refined_m = Median(ref_m);
  return e;
}

// Objects as sorted face lists.
void LoadObjects(db::Database& db, const char* source_a, const char* source_b,
                 const std::set<std::string>& classes,
                 std::vector<std::pair<std::string, double>>* objects,
                 std::vector<std::vector<uint32_t>>* faces, std::vector<int64_t>* ids,
                 const std::optional<std::set<int64_t>>& accepted = std::nullopt) {
  std::map<int64_t, size_t> index;
  db::Statement s = db.Prepare(sql::kEvalObjects);
  s.BindAll(std::string(source_a), std::string(source_b));
  while (s.Step()) {
    if (!Scored(classes, s.Text(1))) continue;
    if (accepted && !accepted->count(s.Int(0))) continue;
    index[s.Int(0)] = objects->size();
    objects->emplace_back(s.Text(1), s.Double(2));
    ids->push_back(s.Int(0));
  }
  faces->assign(objects->size(), {});
  for (auto& [id, f] : db::ReadObjectFaces(db)) {
    auto it = index.find(id);
    if (it != index.end()) (*faces)[it->second] = std::move(f);
  }
}

// Faces that some ground-truth camera sees (first hits from the true poses).
std::vector<bool> ObservedFaces(db::Database& gt, const Mesh& mesh) {
  const RaycastScene scene(mesh);
  std::vector<bool> seen(mesh.NumFaces(), false);
  std::vector<RayHit> hits;
  for (const db::PanoramaRow& p : db::ReadCameraImages(gt)) {
    hits.resize(static_cast<size_t>(p.width) * p.height);
    scene.FirstHitsImage(p.world_from_camera, p.Model(), hits.data());
    for (const RayHit& hit : hits) {
      if (hit.face != kInvalidFace) seen[hit.face] = true;
    }
  }
  return seen;
}

// Rooms and per-face room labels of one database.
void LoadRooms(db::Database& db, size_t faces, std::vector<int32_t>* label,
               std::vector<std::string>* category, std::vector<std::string>* names = nullptr,
               std::map<int64_t, int32_t>* index_of = nullptr) {
  std::map<int64_t, int32_t> index;
  db::Statement r = db.Prepare(sql::kEvalRooms);
  while (r.Step()) {
    index[r.Int(0)] = static_cast<int32_t>(category->size());
    category->push_back(r.Text(1));
    if (names) names->push_back(r.Text(2));
  }
  if (index_of) *index_of = index;
  label->assign(faces, -1);
  for (const auto& [id, room_faces] : db::ReadRoomFaces(db)) {
    auto it = index.find(id);
    if (it == index.end()) continue;
    for (uint32_t f : room_faces) {
      if (f < faces) (*label)[f] = it->second;
    }
  }
}

// The mesh modality: COCO AP over objects as face sets, and the counts of the graph as stored.
void EvaluateMesh(db::Database& gt, db::Database& pred, const Mesh& mesh, bool pred_is_truth,
                  const std::optional<std::set<int64_t>>& accepted,
                  const std::vector<db::Database*>& seen_by, EvalReport* report) {
  std::vector<std::pair<std::string, double>> go, po;
  std::vector<std::vector<uint32_t>> gf, pf;
  std::vector<int64_t> gid, pid;
  LoadObjects(gt, "ground_truth", "ground_truth", {}, &go, &gf, &gid);
  if (pred_is_truth) {
    LoadObjects(pred, "ground_truth", "ground_truth", report->classes, &po, &pf, &pid);
  } else {
    LoadObjects(pred, "automatic", "manual", report->classes, &po, &pf, &pid, accepted);
  }
  // Faces no panorama sees (bottoms, backs against walls, insides) count for neither side: no
  // image-based method can label them (docs/EVALUATION.md). Cameras of --seen-by count too.
  std::vector<bool> seen = ObservedFaces(gt, mesh);
  for (db::Database* other : seen_by) {
    const std::vector<bool> also = ObservedFaces(*other, mesh);
    for (size_t f = 0; f < seen.size(); ++f) seen[f] = seen[f] || also[f];
  }
  std::vector<double> area(mesh.NumFaces()), full_area(mesh.NumFaces());
  for (size_t f = 0; f < area.size(); ++f) {
    full_area[f] = mesh.FaceArea(f);
    area[f] = seen[f] ? full_area[f] : 0.0;
  }
  // Truth and no prediction is AP 0 (every true object missed); no truth leaves it undefined.
  if (!po.empty() || !go.empty()) {
    EvalImage im;
    for (const auto& [cls, score] : go) im.gts.push_back({cls});
    for (const auto& [cls, score] : po) im.dts.push_back({cls, score});
    report->mesh = EvaluateCoco(
        {im}, [&](size_t, size_t d, size_t g) { return FaceSetIoU(pf[d], gf[g], area); });
  }
  // Counts per true room: an object lies in the true room that holds most of its face area.
  std::vector<int32_t> face_room;
  std::vector<std::string> categories, room_names;
  LoadRooms(gt, mesh.NumFaces(), &face_room, &categories, &room_names);
  auto count_objects = [&](const std::vector<std::pair<std::string, double>>& objects,
                           std::vector<std::vector<uint32_t>>& faces,
                           const std::vector<int64_t>& ids) {
    std::vector<CountObject> out;
    for (size_t k = 0; k < objects.size(); ++k) {
      std::map<int32_t, double> by_room;
      for (uint32_t f : faces[k]) by_room[face_room[f]] += full_area[f];
      CountObject o{objects[k].first, -1, std::move(faces[k]), ids[k], objects[k].second};
      double best = 0;
      for (const auto& [room, a] : by_room) {
        if (room >= 0 && a > best) {
          best = a;
          o.room = room;
        }
      }
      out.push_back(std::move(o));
    }
    return out;
  };
  report->counts =
      EvaluateCounts(count_objects(go, gf, gid), count_objects(po, pf, pid), room_names, area);
}

std::optional<StructureEval> EvaluateStructure(db::Database& gt, db::Database& pred,
                                               const Mesh& mesh) {
  const std::vector<StructureClass> g = db::ReadFaceStructure(gt, mesh.NumFaces());
  const std::vector<StructureClass> p = db::ReadFaceStructure(pred, mesh.NumFaces());
  auto none = [](const std::vector<StructureClass>& c) {
    return std::all_of(c.begin(), c.end(), [](StructureClass x) { return x == StructureClass::kNone; });
  };
  if (none(g) || none(p)) return std::nullopt;
  std::vector<double> area(mesh.NumFaces());
  for (size_t f = 0; f < area.size(); ++f) area[f] = mesh.FaceArea(f);
  return EvaluateStructureLabels(g, p, area);
}

std::optional<RoomEval> EvaluateRooms(db::Database& gt, db::Database& pred, const Mesh& mesh) {
  std::vector<int32_t> gl, pl;
  std::vector<std::string> gc, pc;
  std::map<int64_t, int32_t> gi, pi;
  LoadRooms(gt, mesh.NumFaces(), &gl, &gc, nullptr, &gi);
  LoadRooms(pred, mesh.NumFaces(), &pl, &pc, nullptr, &pi);
  if (gc.empty() || pc.empty()) return std::nullopt;
  std::vector<double> area(mesh.NumFaces(), 0.0);
  for (size_t f = 0; f < area.size(); ++f) {
    if (mesh.FaceUp(f)) area[f] = mesh.FaceArea(f);
  }
  RoomEval e = EvaluateRoomLabels(gl, gc, pl, pc, area);
  std::map<std::string, int32_t> true_room;
  db::Statement g = gt.Prepare(sql::kEvalCameraRooms);
  while (g.Step()) true_room[g.Text(0)] = gi.at(g.Int(1));
  db::Statement p = pred.Prepare(sql::kEvalCameraRooms);
  while (p.Step()) {
    const auto t = true_room.find(p.Text(0));
    const auto r = pi.find(p.Int(1));
    if (t == true_room.end() || r == pi.end()) continue;
    ++e.cameras;
    e.cameras_in_right_room += e.truth_of_pred[r->second] == t->second;
  }
  return e;
}

nlohmann::ordered_json ScoresJson(const CocoScores& s) {
  return {{"AP", s.ap}, {"AP50", s.ap50}, {"AP75", s.ap75}, {"AR", s.ar}};
}

nlohmann::ordered_json ResultJson(const CocoResult& r) {
  // No true instance: AP and AR are undefined (null), not 0.
  nlohmann::ordered_json j =
      r.gts > 0 ? ScoresJson(r.all)
                : nlohmann::ordered_json{
                      {"AP", nullptr}, {"AP50", nullptr}, {"AP75", nullptr}, {"AR", nullptr}};
  j["per_class"] = nlohmann::ordered_json::object();
  for (const auto& [cls, s] : r.per_class) j["per_class"][cls] = ScoresJson(s);
  j["images"] = r.images;
  j["ground_truth"] = r.gts;
  j["predictions"] = r.dts;
  return j;
}

nlohmann::ordered_json Optional(const std::optional<double>& v) {
  return v ? nlohmann::ordered_json(*v) : nlohmann::ordered_json();
}

nlohmann::ordered_json CountsJson(const CountEval& e) {
  nlohmann::ordered_json cells = nlohmann::ordered_json::array();
  for (const CountCell& c : e.cells) {
    cells.push_back(
        {{"room", c.room}, {"class", c.cls}, {"predicted", c.predicted}, {"truth", c.truth}});
  }
  nlohmann::ordered_json objects = nlohmann::ordered_json::array();
  for (const CountEval::Match& m : e.objects) {
    objects.push_back(
        {{"id", m.id},
         {"class", m.cls},
         {"score", m.score},
         {"truth", m.truth ? nlohmann::ordered_json(*m.truth) : nlohmann::ordered_json()}});
  }
  return {{"ground_truth", e.gt_objects},
          {"predictions", e.pred_objects},
          {"matched", e.matched},
          {"precision", Optional(e.precision)},
          {"recall", Optional(e.recall)},
          {"F1", Optional(e.f1)},
          {"predicted_per_true", Optional(e.pred_per_true)},
          {"exact_cells", e.exact_cells},
          {"exact_cell_share", Optional(e.exact_share)},
          {"cell_mean_abs_error", Optional(e.mean_abs_error)},
          {"cells", cells},
          {"objects", objects}};
}

}  // namespace

CountEval EvaluateCounts(const std::vector<CountObject>& gt, const std::vector<CountObject>& pred,
                         const std::vector<std::string>& room_names,
                         const std::vector<double>& area) {
  CountEval e;
  e.gt_objects = gt.size();
  e.pred_objects = pred.size();
  // One-to-one matches of one class at IoU ≥ 0.5, best overlap first. (Above 0.5 a face set
  // can overlap at most one disjoint other by that much, so the order only settles exact 0.5.)
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t g = 0; g < gt.size(); ++g) {
    for (size_t p = 0; p < pred.size(); ++p) {
      if (gt[g].cls != pred[p].cls) continue;
      const double iou = FaceSetIoU(pred[p].faces, gt[g].faces, area);
      if (iou >= 0.5) pairs.emplace_back(iou, g, p);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) {
    return std::get<0>(a) != std::get<0>(b) ? std::get<0>(a) > std::get<0>(b) : a < b;
  });
  std::vector<bool> g_used(gt.size(), false), p_used(pred.size(), false);
  for (const CountObject& o : pred) e.objects.push_back({o.id, o.cls, o.score, std::nullopt});
  for (const auto& [iou, g, p] : pairs) {
    if (g_used[g] || p_used[p]) continue;
    g_used[g] = p_used[p] = true;
    e.objects[p].truth = gt[g].id;
    ++e.matched;
  }
  const double m = static_cast<double>(e.matched);
  if (!pred.empty()) e.precision = m / pred.size();
  if (!gt.empty()) {
    e.recall = m / gt.size();
    e.pred_per_true = static_cast<double>(pred.size()) / gt.size();
  }
  if (!gt.empty() || !pred.empty()) e.f1 = 2.0 * m / (gt.size() + pred.size());
  std::map<std::pair<int32_t, std::string>, std::pair<size_t, size_t>> cells;
  for (const CountObject& o : gt) ++cells[{o.room, o.cls}].second;
  for (const CountObject& o : pred) ++cells[{o.room, o.cls}].first;
  double abs_error = 0;
  for (const auto& [key, n] : cells) {
    const std::string room = key.first >= 0 && static_cast<size_t>(key.first) < room_names.size()
                                 ? room_names[key.first]
                                 : "(no room)";
    e.cells.push_back({room, key.second, n.first, n.second});
    e.exact_cells += n.first == n.second;
    abs_error += std::abs(static_cast<double>(n.first) - static_cast<double>(n.second));
  }
  if (!cells.empty()) {
    e.exact_share = static_cast<double>(e.exact_cells) / cells.size();
    e.mean_abs_error = abs_error / cells.size();
  }
  return e;
}

StructureEval EvaluateStructureLabels(const std::vector<StructureClass>& gt,
                                      const std::vector<StructureClass>& pred,
                                      const std::vector<double>& area) {
  SG3D_CHECK(gt.size() == pred.size() && gt.size() == area.size(), "structure labels differ in size");
  StructureEval e;
  double inter[kStructureClasses] = {0}, uni[kStructureClasses] = {0};
  for (size_t f = 0; f < gt.size(); ++f) {
    const int g = static_cast<int>(gt[f]), p = static_cast<int>(pred[f]);
    if (g != 0) {
      e.truth_area += area[f];
      if (g == p) e.right_area += area[f];
    }
    if (g != 0 && g == p) inter[g] += area[f];
    if (g != 0) uni[g] += area[f];
    if (p != 0 && p != g) uni[p] += area[f];
  }
  for (int k = 1; k < kStructureClasses; ++k) {
    if (uni[k] > 0) e.iou.emplace_back(StructureClassName(static_cast<StructureClass>(k)), inter[k] / uni[k]);
  }
  return e;
}

RoomEval EvaluateRoomLabels(const std::vector<int32_t>& gt, const std::vector<std::string>& gt_cat,
                            const std::vector<int32_t>& pred,
                            const std::vector<std::string>& pred_cat,
                            const std::vector<double>& area) {
  const size_t ng = gt_cat.size(), np = pred_cat.size();
  std::vector<double> ag(ng, 0.0), ap(np, 0.0), inter(ng * np, 0.0);
  for (size_t f = 0; f < area.size(); ++f) {
    const int32_t g = gt[f], p = pred[f];
    if (g >= 0) ag[g] += area[f];
    if (p >= 0) ap[p] += area[f];
    if (g >= 0 && p >= 0) inter[g * np + p] += area[f];
  }
  RoomEval e;
  e.gt_rooms = ng;
  e.pred_rooms = np;
  auto iou = [&](size_t g, size_t p) {
    const double i = inter[g * np + p], u = ag[g] + ap[p] - i;
    return u > 0 ? i / u : 0.0;
  };
  // One-to-one matches, best overlap first.
  std::vector<std::tuple<double, size_t, size_t>> pairs;
  for (size_t g = 0; g < ng; ++g) {
    for (size_t p = 0; p < np; ++p) {
      if (inter[g * np + p] > 0) pairs.emplace_back(iou(g, p), g, p);
    }
  }
  std::sort(pairs.begin(), pairs.end(), [](const auto& a, const auto& b) { return a > b; });
  std::vector<bool> g_used(ng, false), p_used(np, false);
  std::vector<int64_t> match_of_pred(np, -1);
  std::vector<double> match_iou(ng, 0.0);
  double sum = 0;
  size_t strong = 0, right = 0;
  for (const auto& [v, g, p] : pairs) {
    if (g_used[g] || p_used[p]) continue;
    g_used[g] = p_used[p] = true;
    match_of_pred[p] = static_cast<int64_t>(g);
    match_iou[g] = v;
    sum += v;
    ++e.matched;
    if (v >= 0.5 && !gt_cat[g].empty()) {  // a true room with no category scores nothing
      ++strong;
      right += gt_cat[g] == pred_cat[p];
    }
  }
  e.mean_iou = ng ? sum / ng : 0.0;
  if (strong) e.category_accuracy = static_cast<double>(right) / strong;
  // A predicted room lies in a true room when half of it does and it covers a tenth of it.
  auto part_of = [](double inner, double outer, double i) {
    return inner > 0 && outer > 0 && i >= 0.5 * inner && i >= 0.1 * outer;
  };
  for (size_t g = 0; g < ng; ++g) {
    size_t parts = 0;
    for (size_t p = 0; p < np; ++p) parts += part_of(ap[p], ag[g], inter[g * np + p]);
    e.over_segmented += parts >= 2;
  }
  for (size_t p = 0; p < np; ++p) {
    size_t parts = 0;
    for (size_t g = 0; g < ng; ++g) parts += part_of(ag[g], ap[p], inter[g * np + p]);
    e.under_segmented += parts >= 2;
  }
  for (size_t g = 0; g < ng; ++g) {
    if (match_iou[g] >= 0.5 || ag[g] <= 0) continue;
    for (size_t p = 0; p < np; ++p) {
      const int64_t owner = match_of_pred[p];
      if (owner >= 0 && owner != static_cast<int64_t>(g) && inter[g * np + p] >= 0.5 * ag[g]) {
        ++e.swallowed;
        break;
      }
    }
  }
  e.truth_of_pred.assign(match_of_pred.begin(), match_of_pred.end());
  return e;
}

EvalReport Evaluate(db::Database& gt, db::Database& pred, const EvalOptions& options) {
  // Any ground truth of the same mesh will do: one ingested from the same scan with its room
  // labels, or built from another scan.json around the same mesh (issue 13).
  RequireBuilding(gt);
  RequireBuilding(pred);
  if (db::StoredMeshChecksum(gt) != db::StoredMeshChecksum(pred)) {
    Fail(pred.path(), " and ", gt.path(),
         " hold different meshes (mesh.checksum differs): refusing to compare");
  }
  EvalReport report;
  report.stage = options.stage;
  if (report.stage.empty()) {
    db::Statement s = pred.Prepare(sql::kEvalStagePresent);
    s.BindAll(std::string("project"));
    s.Step();
    // The project stage's, also when it ran and found nothing (schema 4 records that).
    const bool projected =
        s.Int(0) > 0 || (pred.SchemaVersion() >= 4 && db::StageIsCurrent(pred, "project"));
    report.stage = projected ? "project" : "aggregate";
  } else if (report.stage != "project" && report.stage != "aggregate" &&
             report.stage != "ground_truth") {
    Fail("--stage: expected project, aggregate or ground_truth, got '", report.stage, "'");
  }
  std::optional<std::set<int64_t>> accepted;
  if (options.accepted_only) {
    if (report.stage != "project") {
      Fail("--accepted-only: verdicts are on objects, which the project stage makes (got --stage ",
           report.stage, ")");
    }
    accepted = AcceptedObjects(pred);
  }
  report.accepted_only = options.accepted_only;
  for (db::Database* other : options.seen_by) {
    RequireBuilding(*other);
    if (db::StoredMeshChecksum(*other) != db::StoredMeshChecksum(gt)) {
      Fail("--seen-by ", other->path(), ": its mesh is not ", gt.path(),
           "'s (mesh.checksum differs): its cameras see other faces");
    }
    report.seen_by.push_back(other->path());
  }
  report.classes = TruthClasses(gt);
  // Read once for the modalities that weigh faces (the same mesh as gt's: the checksums agree).
  const Mesh mesh = db::ReadMesh(pred);
  report.panorama = EvaluatePanoramas(gt, pred, report.stage, report.classes, accepted);
  if (report.stage == "project" || report.stage == "ground_truth") {
    EvaluateMesh(gt, pred, mesh, report.stage == "ground_truth", accepted, options.seen_by,
                 &report);
  }
  report.rooms = EvaluateRooms(gt, pred, mesh);
  report.poses = EvaluatePoses(gt, pred);
  report.structure = EvaluateStructure(gt, pred, mesh);
  return report;
}

std::string EvalToJson(const EvalReport& r) {
  nlohmann::ordered_json j;
  j["stage"] = r.stage;
  if (r.accepted_only) j["accepted_only"] = true;
  if (!r.seen_by.empty()) j["seen_by"] = r.seen_by;
  if (!r.classes.empty()) j["classes"] = r.classes;
  j["panorama"] = ResultJson(r.panorama);
  j["mesh"] = r.mesh ? ResultJson(*r.mesh) : nlohmann::ordered_json();
  j["counts"] = r.counts ? CountsJson(*r.counts) : nlohmann::ordered_json();
  if (r.rooms) {
    const RoomEval& e = *r.rooms;
    j["rooms"] = {
        {"mIoU", e.mean_iou},
        {"over_segmented", e.over_segmented},
        {"under_segmented", e.under_segmented},
        {"swallowed", e.swallowed},
        {"cameras", e.cameras},
        {"cameras_in_right_room", e.cameras_in_right_room},
        {"category_accuracy", e.category_accuracy ? nlohmann::ordered_json(*e.category_accuracy)
                                                  : nlohmann::ordered_json()},
        {"ground_truth", e.gt_rooms},
        {"predictions", e.pred_rooms},
        {"matched", e.matched}};
  } else {
    j["rooms"] = nullptr;
  }
  if (r.poses) {
    const PoseEval& e = *r.poses;
    j["poses"] = {{"cameras", e.cameras},
                  {"improved", e.improved},
                  {"registered_rotation_deg", e.registered_deg},
                  {"refined_rotation_deg", e.refined_deg},
                  {"registered_position_m", e.registered_m},
                  {"refined_position_m", e.refined_m}};
  } else {
    j["poses"] = nullptr;
  }
  if (r.structure) {
    const StructureEval& e = *r.structure;
    nlohmann::ordered_json iou = nlohmann::ordered_json::object();
    for (const auto& [cls, v] : e.iou) iou[cls] = v;
    j["structure"] = {{"truth_area_m2", e.truth_area},
                      {"right_share", e.truth_area > 0 ? e.right_area / e.truth_area : 0.0},
                      {"iou", iou}};
  } else {
    j["structure"] = nullptr;
  }
  return j.dump(2);
}

std::string EvalToText(const EvalReport& r) {
  std::ostringstream out;
  char buf[256];
  auto line = [&](const char* name, const CocoResult& c) {
    if (c.gts == 0) {  // AP and AR are undefined without truth: say so, not 0.000
      std::snprintf(buf, sizeof buf,
                    "%-9s AP n/a    AP50 n/a    AP75 n/a    AR n/a     (%zu images, no true "
                    "instances, %zu predicted)\n",
                    name, c.images, c.dts);
      out << buf;
      return;
    }
    std::snprintf(
        buf, sizeof buf,
        "%-9s AP %.3f  AP50 %.3f  AP75 %.3f  AR %.3f   (%zu images, %zu true, %zu predicted)\n",
        name, c.all.ap, c.all.ap50, c.all.ap75, c.all.ar, c.images, c.gts, c.dts);
    out << buf;
  };
  out << "stage evaluated: " << r.stage << (r.accepted_only ? ", accepted objects only" : "")
      << "\n";
  if (!r.classes.empty()) {
    out << "classes scored: the truth's annotated ones (";
    for (auto it = r.classes.begin(); it != r.classes.end(); ++it) {
      out << (it == r.classes.begin() ? "" : ", ") << *it;
    }
    out << "); other predictions are not scored\n";
  }
  line("panorama", r.panorama);
  if (!r.seen_by.empty()) {
    out << "mesh faces counted: seen by the truth's cameras or those of";
    for (const std::string& p : r.seen_by) out << " " << p;
    out << "\n";
  }
  if (r.mesh) {
    line("mesh", *r.mesh);
  } else {
    out << "mesh      (no true and no predicted objects)\n";
  }
  if (r.counts) {
    const CountEval& c = *r.counts;
    auto v = [](const std::optional<double>& x) {
      char b[16];
      if (!x) return std::string("n/a");
      std::snprintf(b, sizeof b, "%.3f", *x);
      return std::string(b);
    };
    std::snprintf(buf, sizeof buf,
                  "counts    F1 %s  precision %s  recall %s  predicted per true %s   (%zu true, "
                  "%zu predicted, %zu matched at IoU >= 0.5)\n",
                  v(c.f1).c_str(), v(c.precision).c_str(), v(c.recall).c_str(),
                  v(c.pred_per_true).c_str(), c.gt_objects, c.pred_objects, c.matched);
    out << buf;
    std::snprintf(
        buf, sizeof buf, "          (room, class) cells exact %s (%zu of %zu)  mean abs error %s\n",
        v(c.exact_share).c_str(), c.exact_cells, c.cells.size(), v(c.mean_abs_error).c_str());
    out << buf;
  }
  if (r.rooms) {
    const RoomEval& e = *r.rooms;
    std::snprintf(
        buf, sizeof buf,
        "rooms     mIoU %.3f  over-segmented %zu  under-segmented %zu  swallowed %zu  category "
        "accuracy %s   (%zu true, %zu predicted)\n",
        e.mean_iou, e.over_segmented, e.under_segmented, e.swallowed,
        e.category_accuracy ? std::to_string(*e.category_accuracy).substr(0, 5).c_str() : "n/a",
        e.gt_rooms, e.pred_rooms);
    out << buf;
    if (e.cameras) {
      std::snprintf(buf, sizeof buf, "          cameras in the right room %zu of %zu\n",
                    e.cameras_in_right_room, e.cameras);
      out << buf;
    }
  } else {
    out << "rooms     (no rooms on one side: run the rooms stage)\n";
  }
  if (r.poses) {
    const PoseEval& e = *r.poses;
    std::snprintf(buf, sizeof buf,
                  "poses     median error against the true poses: registered %.3f deg %.3f m, "
                  "refined %.3f deg %.3f m   (%zu cameras, %zu closer in rotation)\n",
                  e.registered_deg, e.registered_m, e.refined_deg, e.refined_m, e.cameras,
                  e.improved);
    out << buf;
  }
  if (r.structure) {
    const StructureEval& e = *r.structure;
    std::snprintf(buf, sizeof buf, "structure %.3f of the true structure's area classed right",
                  e.truth_area > 0 ? e.right_area / e.truth_area : 0.0);
    out << buf << "; IoU";
    for (const auto& [cls, v] : e.iou) {
      std::snprintf(buf, sizeof buf, " %s %.3f", cls.c_str(), v);
      out << buf;
    }
    std::snprintf(buf, sizeof buf, "   (%.1f m² true)\n", e.truth_area);
    out << buf;
  } else {
    out << "structure (no structure classes on one side: run the project stage)\n";
  }
  return out.str();
}

}  // namespace sg3d
