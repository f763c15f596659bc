#include "mvc/mvc.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>
#include <tbb/parallel_sort.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <unordered_map>
#include <unordered_set>

#include "geometry/floors.h"
#include "geometry/object_prior.h"
#include "geometry/structure.h"
#include "util/disjoint_sets.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

void MvcOptions::Check() const {
  if (mode != "full" && mode != "none") Fail("--mvc: expected full or none, got '", mode, "'");
  if (view_weights != "distance" && view_weights != "distance-angle") {
    Fail("--mvc-weights: expected distance or distance-angle, got '", view_weights, "'");
  }
  if (max_views_per_face < 0 || max_views_per_face > 100000) {
    Fail("--max-views-per-face: expected 0 (all) to 100000, got ", max_views_per_face);
  }
  if (!(weld_tolerance_m > 0 && weld_tolerance_m < 0.1)) {
    Fail("mvc: weld tolerance must be in (0, 0.1) m");
  }
  if (!(bridge_gap_m >= 0 && bridge_gap_m < 1)) Fail("mvc: bridge gap must be in [0, 1) m");
  if (!(min_object_area_m2 >= 0)) Fail("mvc: min object area must be >= 0");
  if (min_single_view_frames < 1 || min_single_view_frames > 1000) {
    Fail("mvc: min single-view frames must be in [1, 1000]");
  }
  if (!(min_object_score >= 0 && min_object_score < 1)) {
    Fail("mvc: min object score must be in [0, 1)");
  }
  if (!(merge_gap_m >= 0 && merge_gap_m < 2)) Fail("mvc: merge gap must be in [0, 2) m");
  if (refine_rounds < 0 || refine_rounds > 5) Fail("mvc: refine rounds must be in [0, 5]");
  if (!(max_refine_deg > 0 && max_refine_deg <= 10)) {
    Fail("mvc: max pose refinement must be in (0, 10] degrees");
  }
  if (!(max_refine_m > 0 && max_refine_m <= 1)) {
    Fail("mvc: max pose refinement must be in (0, 1] m");
  }
  if (!(registration_sigma_deg > 0 && registration_sigma_m > 0)) {
    Fail("mvc: the expected registration error must be > 0");
  }
  if (!(min_refine_gain >= 0 && min_refine_gain < 1)) {
    Fail("mvc: min refinement gain must be in [0, 1)");
  }
}

std::string MvcOptions::ToJson() const {
  return nlohmann::json{{"mode", mode},
                        {"view_weights", view_weights},
                        {"max_views_per_face", max_views_per_face},
                        {"weld_tolerance_m", weld_tolerance_m},
                        {"bridge_gap_m", bridge_gap_m},
                        {"min_object_area_m2", min_object_area_m2},
                        {"min_single_view_frames", min_single_view_frames},
                        {"min_object_score", min_object_score},
                        {"merge_gap_m", merge_gap_m},
                        {"refine_rounds", mode == "full" ? refine_rounds : 0},
                        {"max_refine_deg", max_refine_deg},
                        {"max_refine_m", max_refine_m},
                        {"min_refine_gain", min_refine_gain},
                        {"registration_sigma_deg", registration_sigma_deg},
                        {"registration_sigma_m", registration_sigma_m},
                        {"depth_refine", depth_refine}}
      .dump();
}

MvcOptions MvcOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("project options", text);
  MvcOptions o;
  j.Get("mode", &o.mode);
  // Rows written before these options existed voted with every view.
  o.max_views_per_face = 0;
  j.Get("view_weights", &o.view_weights);
  j.Get("max_views_per_face", &o.max_views_per_face);
  j.Get("weld_tolerance_m", &o.weld_tolerance_m);
  j.Get("bridge_gap_m", &o.bridge_gap_m);
  j.Get("min_object_area_m2", &o.min_object_area_m2);
  j.Get("min_single_view_frames", &o.min_single_view_frames);
  j.Get("min_object_score", &o.min_object_score);
  j.Get("merge_gap_m", &o.merge_gap_m);
  j.Get("refine_rounds", &o.refine_rounds);  // 0 unless mode is full: it refines only then
  j.Get("max_refine_deg", &o.max_refine_deg);
  j.Get("max_refine_m", &o.max_refine_m);
  j.Get("min_refine_gain", &o.min_refine_gain);
  j.Get("registration_sigma_deg", &o.registration_sigma_deg);
  j.Get("registration_sigma_m", &o.registration_sigma_m);
  o.depth_refine = false;  // rows written before it existed refined by outlines alone
  j.Get("depth_refine", &o.depth_refine);
  return o;
}

namespace {

// What one panorama says about one face: the instance most of its pixels on the face belong to
// (0: background), and the view's weight (MvcOptions::view_weights).
struct Observation {
  uint32_t face;
  uint32_t pano;
  uint32_t instance;  // 1-based within the panorama, 0 = background
  float weight;
};

void PaintInstances(const MvcPanorama& p, std::vector<uint32_t>* labels) {
  labels->assign(static_cast<size_t>(p.width) * p.height, 0);
  for (size_t i = 0; i < p.instances.size(); ++i) {
    const Rle& rle = p.instances[i].mask;
    SG3D_CHECK(rle.width == p.width && rle.height == p.height, "instance mask of another size");
    PaintMask(rle, static_cast<uint32_t>(i + 1), labels->data());
  }
}

// Per face, the label with the largest total weight among (face, label, weight) votes; faces
// without votes keep 0. Ties go to the smaller label (background first).
std::vector<int> WeightedMajority(size_t faces,
                                  std::vector<std::tuple<uint32_t, int, float>>* votes) {
  tbb::parallel_sort(votes->begin(), votes->end());
  std::vector<int> winner(faces, 0);
  size_t i = 0;
  while (i < votes->size()) {
    const uint32_t f = std::get<0>((*votes)[i]);
    int best = 0;
    float best_w = -1;
    while (i < votes->size() && std::get<0>((*votes)[i]) == f) {
      const int label = std::get<1>((*votes)[i]);
      float w = 0;
      while (i < votes->size() && std::get<0>((*votes)[i]) == f &&
             std::get<1>((*votes)[i]) == label) {
        w += std::get<2>((*votes)[i]);
        ++i;
      }
      if (w > best_w) {
        best_w = w;
        best = label;
      }
    }
    winner[f] = best;
  }
  return winner;
}

// Spatial hash of a position in cells of edge `cell`, shifted by (dx, dy, dz) cells.
int64_t CellKey(const Eigen::Vector3d& v, double cell, int dx, int dy, int dz) {
  const int64_t x = static_cast<int64_t>(std::floor(v.x() / cell)) + dx;
  const int64_t y = static_cast<int64_t>(std::floor(v.y() / cell)) + dy;
  const int64_t z = static_cast<int64_t>(std::floor(v.z() / cell)) + dz;
  return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
}

// Calls visit(a, b) for the items a < b of `points` (item, position) that lie within `gap` of
// each other and for which same(a, b) holds and joined(a, b) does not.
template <typename Same, typename Joined, typename Visit>
void ForClosePairs(const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& points, double gap,
                   Same same, Joined joined, Visit visit) {
  if (points.empty()) return;
  const double cell = std::max(gap, 1e-6);
  std::unordered_map<int64_t, std::vector<uint32_t>> grid;  // cell → indices into points
  for (uint32_t i = 0; i < points.size(); ++i) {
    grid[CellKey(points[i].second, cell, 0, 0, 0)].push_back(i);
  }
  const double gap2 = gap * gap;
  for (uint32_t i = 0; i < points.size(); ++i) {
    const auto& [a, v] = points[i];
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(CellKey(v, cell, dx, dy, dz));
          if (it == grid.end()) continue;
          for (uint32_t j : it->second) {
            const uint32_t b = points[j].first;
            if (b <= a || !same(a, b) || joined(a, b)) continue;
            if ((points[j].second - v).squaredNorm() <= gap2) visit(a, b);
          }
        }
      }
    }
  }
}

// One point per item per cube of edge `cell` (the first in input order), so that ForClosePairs
// stays near-linear on dense meshes: at 1 M faces a 25 cm cell held thousands of one piece's
// vertices and the pair search took most of the project stage. The least distance between two
// items' representatives differs from theirs by at most 2·√3·cell; callers pick cell a small
// fraction of their gap (the gaps are judgements, not measurements).
std::vector<std::pair<uint32_t, Eigen::Vector3d>> Representatives(
    const std::vector<std::pair<uint32_t, Eigen::Vector3d>>& points, double cell) {
  struct Key {
    uint32_t item;
    int64_t x, y, z;
    bool operator==(const Key& o) const {
      return item == o.item && x == o.x && y == o.y && z == o.z;
    }
  };
  struct Hash {
    size_t operator()(const Key& k) const {
      return static_cast<size_t>((k.x * 73856093) ^ (k.y * 19349663) ^ (k.z * 83492791) ^
                                 (static_cast<int64_t>(k.item) * 2654435761LL));
    }
  };
  std::unordered_set<Key, Hash> seen;
  seen.reserve(points.size());
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> out;
  for (const auto& [item, p] : points) {
    const Key k{item, static_cast<int64_t>(std::floor(p.x() / cell)),
                static_cast<int64_t>(std::floor(p.y() / cell)),
                static_cast<int64_t>(std::floor(p.z() / cell))};
    if (seen.insert(k).second) out.emplace_back(item, p);
  }
  return out;
}

// Everything the stage derives from the panoramas and the mesh once, shared by the passes.
struct Context {
  const Mesh& mesh;
  const std::vector<MvcPanorama>& panoramas;
  const MvcOptions& options;
  RaycastScene scene;
  std::vector<Eigen::Vector3d> centroid, normal;
  std::vector<double> area;
  std::map<std::string, int> label_of;  // class names ↔ labels 1..K; 0 is background
  std::vector<std::string> names = {""};
  std::vector<std::vector<int>> instance_label;  // per panorama, per instance: its class label
  // Structure (geometry/structure.h): walking surfaces, walls, ceilings. They are no object's,
  // though the masks spill onto them beside objects.
  std::vector<bool> structure;
  std::vector<StructureClass> structure_classes;  // what each face is, for face_structure
  std::vector<uint32_t> weld;  // per vertex, its welded vertex (weld_tolerance_m)
  const bool angle_weights;    // view_weights "distance-angle"

  Context(const Mesh& m, const std::vector<MvcPanorama>& p, const MvcOptions& o)
      : mesh(m),
        panoramas(p),
        options(o),
        scene(m),
        angle_weights(o.view_weights == "distance-angle") {
    const size_t nf = mesh.NumFaces();
    centroid.resize(nf);
    normal.resize(nf);
    area.resize(nf);
    for (size_t f = 0; f < nf; ++f) {
      centroid[f] = mesh.FaceCentroid(f);
      normal[f] = mesh.FaceNormal(f);
      area[f] = mesh.FaceArea(f);
    }
    for (const auto& pano : panoramas) {
      std::vector<int> labels;
      for (const auto& i : pano.instances) {
        auto [it, added] = label_of.emplace(i.cls, static_cast<int>(names.size()));
        if (added) names.push_back(i.cls);
        labels.push_back(it->second);
      }
      instance_label.push_back(std::move(labels));
    }
    structure_classes = StructureClasses(mesh, &structure);
    weld = mesh.WeldedVertices(options.weld_tolerance_m);
  }
  // The weight of the view from `camera` (world, m) on face f (MvcOptions::view_weights).
  float ViewWeight(uint32_t f, const Eigen::Vector3d& camera) const {
    const Eigen::Vector3d to_camera = camera - centroid[f];
    const double d = std::max(to_camera.norm(), 1e-3);
    double w = 1.0 / d;
    if (angle_weights) {
      w *= std::clamp(std::abs(normal[f].dot(to_camera)) / d, 0.1, 1.0);
    }
    return static_cast<float>(w);
  }
  int LabelOf(const Observation& o) const {
    return o.instance == 0 ? 0 : instance_label[o.pano][o.instance - 1];
  }
};

// Drops all but the `cap` strongest observations of each face (ties: the earlier panorama), in
// place and keeping the order of the rest, so that a build where no face has more views than
// that is the same with or without the cap. views[f] counts f's observations in obs.
void KeepStrongest(size_t cap, std::vector<uint32_t>* views, std::vector<Observation>* obs) {
  if (std::none_of(views->begin(), views->end(), [cap](uint32_t n) { return n > cap; })) return;
  std::vector<uint32_t> order;  // the observations of faces over the cap
  for (uint32_t i = 0; i < obs->size(); ++i) {
    if ((*views)[(*obs)[i].face] > cap) order.push_back(i);
  }
  std::sort(order.begin(), order.end(), [obs](uint32_t a, uint32_t b) {
    const Observation &x = (*obs)[a], &y = (*obs)[b];
    if (x.face != y.face) return x.face < y.face;
    if (x.weight != y.weight) return x.weight > y.weight;
    return a < b;
  });
  std::vector<bool> drop(obs->size(), false);
  for (size_t i = 0, rank = 0; i < order.size(); ++i) {
    rank = i > 0 && (*obs)[order[i]].face == (*obs)[order[i - 1]].face ? rank + 1 : 0;
    if (rank >= cap) drop[order[i]] = true;
  }
  size_t out = 0;
  for (size_t i = 0; i < obs->size(); ++i) {
    if (!drop[i]) (*obs)[out++] = (*obs)[i];
  }
  obs->resize(out);
  for (uint32_t& n : *views) n = std::min<uint32_t>(n, static_cast<uint32_t>(cap));
}

// 1–2. Visibility and observations: per panorama (cast from `poses`), per face it sees, its
// majority instance.
std::vector<Observation> Observe(const Context& c, const std::vector<Pose>& poses,
                                 Progress* progress) {
  std::vector<Observation> obs;
  std::vector<RayHit> hits;
  std::vector<uint32_t> pixel_instance;
  std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (face, instance)
  const size_t cap = static_cast<size_t>(c.options.max_views_per_face);
  std::vector<uint32_t> views(c.mesh.NumFaces(), 0);  // observations per face in obs
  for (size_t p = 0; p < c.panoramas.size(); ++p) {
    const MvcPanorama& pano = c.panoramas[p];
    hits.resize(static_cast<size_t>(pano.width) * pano.height);
    c.scene.FirstHitsImage(poses[p], pano.Model(), hits.data());
    PaintInstances(pano, &pixel_instance);
    pairs.clear();
    for (size_t i = 0; i < hits.size(); ++i) {
      if (hits[i].face != kInvalidFace) pairs.emplace_back(hits[i].face, pixel_instance[i]);
    }
    tbb::parallel_sort(pairs.begin(), pairs.end());
    size_t i = 0;
    while (i < pairs.size()) {
      const uint32_t f = pairs[i].first;
      uint32_t best = 0;
      size_t best_n = 0;
      while (i < pairs.size() && pairs[i].first == f) {
        const uint32_t inst = pairs[i].second;
        size_t n = 0;
        while (i < pairs.size() && pairs[i].first == f && pairs[i].second == inst) {
          ++n;
          ++i;
        }
        if (n > best_n) {
          best_n = n;
          best = inst;
        }
      }
      obs.push_back({f, static_cast<uint32_t>(p), best, c.ViewWeight(f, poses[p].position)});
      ++views[f];
    }
    if (cap && obs.size() > 2 * cap * views.size()) KeepStrongest(cap, &views, &obs);
    if (progress) progress->Add();
  }
  if (cap) KeepStrongest(cap, &views, &obs);
  return obs;
}

// 3–4. Per-face labels: round 1 (weighted) majority; round 2 (mode full) each panorama
// instance's face group takes its most present round-1 label by area and the groups re-vote.
std::vector<int> VoteFaces(const Context& c, const std::vector<Observation>& obs) {
  const bool weighted = c.options.mode == "full";
  std::vector<std::tuple<uint32_t, int, float>> votes;
  votes.reserve(obs.size());
  for (const Observation& o : obs) {
    votes.emplace_back(o.face, c.LabelOf(o), weighted ? o.weight : 1.0f);
  }
  std::vector<int> face_label = WeightedMajority(c.mesh.NumFaces(), &votes);
  if (!weighted) return face_label;
  std::map<std::pair<uint32_t, uint32_t>, std::map<int, double>> group_votes;
  for (const Observation& o : obs) {
    if (o.instance) group_votes[{o.pano, o.instance}][face_label[o.face]] += c.area[o.face];
  }
  std::map<std::pair<uint32_t, uint32_t>, int> group_label;
  for (const auto& [g, hist] : group_votes) {
    int best = 0;
    double best_a = -1;
    for (const auto& [label, a] : hist) {
      if (a > best_a) {
        best_a = a;
        best = label;
      }
    }
    group_label[g] = best;  // 0: dropped, its faces vote background
  }
  votes.clear();
  for (const Observation& o : obs) {
    const int label = o.instance ? group_label.at({o.pano, o.instance}) : 0;
    votes.emplace_back(o.face, label, o.weight);
  }
  return WeightedMajority(c.mesh.NumFaces(), &votes);
}

// 6. 3D connected components over faces of one label: shared (welded) vertices, and gaps up to
// bridge_gap_m between vertices (scanned meshes are fragmented). Sorted face lists, ordered by
// their first face.
std::vector<std::vector<uint32_t>> Components(const Context& c,
                                              const std::vector<int>& face_label) {
  const size_t nf = c.mesh.NumFaces();
  DisjointSets sets(nf);
  // Faces of one label that share a (welded) vertex first: exact and linear. Then the gaps,
  // between representatives (a sixth of the gap apart) of what is joined so far.
  {
    std::vector<uint32_t> first_face(c.mesh.NumVertices(), kInvalidFace);
    for (uint32_t f = 0; f < nf; ++f) {
      if (!face_label[f]) continue;
      for (int k = 0; k < 3; ++k) {
        uint32_t& g = first_face[c.weld[c.mesh.faces[3 * f + k]]];
        if (g == kInvalidFace) {
          g = f;
        } else if (face_label[g] == face_label[f]) {
          sets.Union(g, f);
        }
      }
    }
  }
  const double gap = std::max(c.options.bridge_gap_m, c.options.weld_tolerance_m);
  std::vector<std::pair<uint32_t, Eigen::Vector3d>> points;
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_label[f]) continue;
    for (int k = 0; k < 3; ++k) points.emplace_back(sets.Find(f), c.mesh.FaceVertex(f, k));
  }
  points = Representatives(points, gap / 6);
  ForClosePairs(
      points, gap,
      [&](uint32_t a, uint32_t b) { return face_label[a] == face_label[b]; },
      [&](uint32_t a, uint32_t b) { return sets.Find(a) == sets.Find(b); },
      [&](uint32_t a, uint32_t b) { sets.Union(a, b); });
  std::map<uint32_t, std::vector<uint32_t>> by_root;
  for (uint32_t f = 0; f < nf; ++f) {
    if (face_label[f]) by_root[sets.Find(f)].push_back(f);
  }
  std::vector<std::vector<uint32_t>> out;
  for (auto& [root, faces] : by_root) out.push_back(std::move(faces));
  return out;
}

SurfaceShape ShapeOf(const Mesh& mesh, const std::vector<uint32_t>& faces) {
  std::vector<Eigen::Vector3d> pts;
  pts.reserve(3 * faces.size());
  for (uint32_t f : faces) {
    for (int k = 0; k < 3; ++k) pts.push_back(mesh.FaceVertex(f, k));
  }
  return ShapeOfPoints(pts);
}

// Why a piece of class `cls` cannot be a whole object by its size and shape (docs/MVC.md), or
// "" if it can.
std::string ShapeProblem(const std::string& cls, double area, const SurfaceShape& shape,
                         const MvcOptions& options) {
  if (area < options.min_object_area_m2) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "surface %.4f m2 below %.4f m2", area,
                  options.min_object_area_m2);
    return buf;
  }
  return ShapeProblem(cls, shape);
}

struct Pieces {
  std::vector<MvcObject> objects, rejected;
};

// Why a piece is not an object under the rule of docs/MVC.md, or "" if it is one.
std::string Implausible(const MvcObject& o, double area, const SurfaceShape& shape,
                        const MvcOptions& options) {
  if (o.views < 2 && o.frames < options.min_single_view_frames) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "one panorama, %d frame%s below %d (one fleeting detection)",
                  o.frames, o.frames == 1 ? "" : "s", options.min_single_view_frames);
    return buf;
  }
  if (o.score < options.min_object_score) {
    char buf[96];
    std::snprintf(buf, sizeof buf, "score %.3f below %.3f", o.score, options.min_object_score);
    return buf;
  }
  return ShapeProblem(o.cls, area, shape, options);
}

// 7. One object per thing (docs/MVC.md): a piece within merge_gap_m of a piece of its class
// joins it when more panoramas cover both with one instance than with two and it could not be
// a whole object by itself (two whole chairs that the panoramas see as one instance stay two);
// a piece that is the main piece of no instance (a leak of an instance that lies mostly
// elsewhere) is not an object, nor is one that no object of its class could be (Implausible).
// Views and scores on the way.
// The state of Consolidate: the pieces, and what the panoramas' instances say of them.
class Consolidation {
 public:
  Consolidation(const Context& c, const std::vector<Observation>& obs,
                const std::vector<int>& face_label, std::vector<std::vector<uint32_t>> pieces)
      : c_(c), obs_(obs), face_label_(face_label), pieces_(std::move(pieces)),
        piece_of_(c.mesh.NumFaces(), -1), new_index_(pieces_.size()) {
    std::iota(new_index_.begin(), new_index_.end(), 0u);
    Gather();
  }

  // Fragments of one class within merge_gap_m of a piece join the piece the panoramas tie them
  // to most (then the largest), so that a fragment between two chairs does not chain them into
  // one object; a part that could be a whole object by itself is kept apart for now.
  void JoinFragments() {
    const auto cover = Covers();
    DisjointSets merged(pieces_.size());
    std::vector<double> area(pieces_.size(), 0.0);
    for (size_t k = 0; k < pieces_.size(); ++k) {
      for (uint32_t f : pieces_[k]) area[k] += c_.area[f];
    }
    std::vector<int> whole(pieces_.size(), -1);  // could be a whole object alone; -1: not known
    auto could_be_whole = [&](uint32_t k) {
      if (whole[k] < 0) {
        whole[k] = ShapeProblem(c_.names[face_label_[pieces_[k][0]]], area[k],
                                ShapeOf(c_.mesh, pieces_[k]), c_.options)
                       .empty();
      }
      return whole[k] == 1;
    };
    std::map<uint32_t, std::tuple<int, double, uint32_t>> partner;  // part → (margin, area, piece)
    for (const auto& [a, b] : ClosePairs()) {
      int together = 0, apart = 0;
      for (const auto& [p, inst] : cover[a]) {
        auto it = cover[b].find(p);
        if (it != cover[b].end()) (it->second == inst ? together : apart) += 1;
      }
      if (together <= apart) continue;
      const uint32_t part = area[a] < area[b] ? a : b, piece = part == a ? b : a;
      const std::tuple<int, double, uint32_t> candidate{together - apart, area[piece], piece};
      auto& choice = could_be_whole(part) ? whole_partner_ : partner;
      auto [it, added] = choice.emplace(part, candidate);
      if (!added && std::get<0>(candidate) > std::get<0>(it->second)) it->second = candidate;
      if (!added && std::get<0>(candidate) == std::get<0>(it->second) &&
          std::get<1>(candidate) > std::get<1>(it->second)) {
        it->second = candidate;
      }
    }
    for (const auto& [part, p] : partner) merged.Union(part, std::get<2>(p));
    Regroup(merged);
    Gather();
    FindMains();
  }

  // A part kept apart because it could be a whole object, which then is the main piece of no
  // instance, is not a second object after all: it joins the main piece it was tied to (one
  // toilet's seat and tank, detected as one instance everywhere, are one object).
  void JoinWholeParts() {
    DisjointSets merged(pieces_.size());
    bool any = false;
    for (const auto& [part, p] : whole_partner_) {
      const uint32_t a = new_index_[part], b = new_index_[std::get<2>(p)];
      if (a != b && !is_main_[a] && is_main_[b]) merged.Union(a, b), any = true;
    }
    if (any) {
      Regroup(merged);
      Gather();
      FindMains();
    }
  }

  // Views, scores and the rule that keeps pieces out. Score: the mean score of the instances
  // that voted the piece's class on its faces, each face weighing its area, × (1 − e^(−views/2)).
  Pieces Finish() {
    const auto cover = Covers();
    std::vector<double> score_sum(pieces_.size(), 0), score_w(pieces_.size(), 0);
    for (const Observation& o : obs_) {
      const int k = piece_of_[o.face];
      if (k < 0 || !o.instance || c_.LabelOf(o) != face_label_[o.face]) continue;
      score_sum[k] += c_.panoramas[o.pano].instances[o.instance - 1].score * c_.area[o.face];
      score_w[k] += c_.area[o.face];
    }
    Pieces out;
    for (size_t k = 0; k < pieces_.size(); ++k) {
      MvcObject o;
      o.cls = c_.names[face_label_[pieces_[k][0]]];
      o.views = static_cast<int>(cover[k].size());
      for (const auto& [pano, instance] : cover[k]) {
        o.frames += c_.panoramas[pano].instances[instance - 1].frames;
      }
      const double mean = score_w[k] > 0 ? score_sum[k] / score_w[k] : 0.0;
      o.score = mean * (1.0 - std::exp(-o.views / 2.0));
      double a = 0;
      for (uint32_t f : pieces_[k]) a += c_.area[f];
      o.rejected = is_main_[k] ? Implausible(o, a, ShapeOf(c_.mesh, pieces_[k]), c_.options)
                               : "part of instances that lie mostly on another piece";
      o.faces = std::move(pieces_[k]);
      (o.rejected.empty() ? out.objects : out.rejected).push_back(std::move(o));
    }
    return out;
  }

 private:
  using InstanceKey = std::pair<uint32_t, uint32_t>;  // (panorama, 1-based instance)

  // seen_[k][p]: area of piece k that panorama p sees; support_[instance][k]: area of piece k on
  // which that instance (of k's class) is its panorama's majority.
  void Gather() {
    for (size_t k = 0; k < pieces_.size(); ++k) {
      for (uint32_t f : pieces_[k]) piece_of_[f] = static_cast<int>(k);
    }
    seen_.assign(pieces_.size(), {});
    support_.clear();
    for (const Observation& o : obs_) {
      const int k = piece_of_[o.face];
      if (k < 0) continue;
      seen_[k][o.pano] += c_.area[o.face];
      if (o.instance && c_.LabelOf(o) == face_label_[o.face]) {
        support_[{o.pano, o.instance}][k] += c_.area[o.face];
      }
    }
  }

  // cover[k][p]: the instance of panorama p holding at least half of what p sees of piece k.
  std::vector<std::map<uint32_t, uint32_t>> Covers() const {
    std::vector<std::map<uint32_t, std::pair<uint32_t, double>>> best(pieces_.size());
    for (const auto& [inst, by_piece] : support_) {
      for (const auto& [k, a] : by_piece) {
        auto& b = best[k][inst.first];
        if (a > b.second) b = {inst.second, a};
      }
    }
    std::vector<std::map<uint32_t, uint32_t>> cover(pieces_.size());
    for (size_t k = 0; k < pieces_.size(); ++k) {
      for (const auto& [p, b] : best[k]) {
        if (b.second >= 0.5 * seen_[k].at(p)) cover[k][p] = b.first;
      }
    }
    return cover;
  }

  // Pieces of one class within merge_gap_m of each other (a < b).
  std::set<std::pair<uint32_t, uint32_t>> ClosePairs() const {
    std::vector<std::pair<uint32_t, Eigen::Vector3d>> points;
    for (size_t k = 0; k < pieces_.size(); ++k) {
      for (uint32_t f : pieces_[k]) {
        for (int j = 0; j < 3; ++j) points.emplace_back(k, c_.mesh.FaceVertex(f, j));
      }
    }
    points = Representatives(points, c_.options.merge_gap_m / 4);
    std::set<std::pair<uint32_t, uint32_t>> close;
    ForClosePairs(
        points, c_.options.merge_gap_m,
        [&](uint32_t a, uint32_t b) {
          return face_label_[pieces_[a][0]] == face_label_[pieces_[b][0]];
        },
        [&](uint32_t a, uint32_t b) { return close.count({a, b}) > 0; },
        [&](uint32_t a, uint32_t b) { close.insert({a, b}); });
    return close;
  }

  // The pieces joined by `sets`; new_index_ maps each piece before the first regroup to its
  // piece.
  void Regroup(DisjointSets& sets) {
    std::map<uint32_t, std::vector<uint32_t>> groups;  // root piece → faces
    for (size_t k = 0; k < pieces_.size(); ++k) {
      auto& g = groups[sets.Find(static_cast<uint32_t>(k))];
      g.insert(g.end(), pieces_[k].begin(), pieces_[k].end());
    }
    std::map<uint32_t, uint32_t> index_of_root;
    pieces_.clear();
    for (auto& [root, faces] : groups) {
      std::sort(faces.begin(), faces.end());
      index_of_root[root] = static_cast<uint32_t>(pieces_.size());
      pieces_.push_back(std::move(faces));
    }
    for (uint32_t& k : new_index_) k = index_of_root.at(sets.Find(k));
  }

  // The main piece of each instance: where most of its supported area lies.
  void FindMains() {
    is_main_.assign(pieces_.size(), false);
    for (const auto& [inst, by_piece] : support_) {
      int best = -1;
      double best_a = 0;
      for (const auto& [k, a] : by_piece) {
        if (a > best_a) {
          best_a = a;
          best = k;
        }
      }
      if (best >= 0) is_main_[best] = true;
    }
  }

  const Context& c_;
  const std::vector<Observation>& obs_;
  const std::vector<int>& face_label_;
  std::vector<std::vector<uint32_t>> pieces_;
  std::vector<int> piece_of_;
  std::vector<std::map<uint32_t, double>> seen_;
  std::map<InstanceKey, std::map<int, double>> support_;
  std::vector<uint32_t> new_index_;
  // part → (margin, area, piece) of the parts that could be whole objects by themselves.
  std::map<uint32_t, std::tuple<int, double, uint32_t>> whole_partner_;
  std::vector<bool> is_main_;
};

Pieces Consolidate(const Context& c, const std::vector<Observation>& obs,
                   const std::vector<int>& face_label, std::vector<std::vector<uint32_t>> pieces) {
  Consolidation s(c, obs, face_label, std::move(pieces));
  s.JoinFragments();
  s.JoinWholeParts();
  return s.Finish();
}

Pieces Label(const Context& c, const std::vector<Pose>& poses, Progress* progress) {
  const std::vector<Observation> obs = Observe(c, poses, progress);
  std::vector<int> face_label = VoteFaces(c, obs);
  for (size_t f = 0; f < face_label.size(); ++f) {  // 5. structure is no object's
    if (c.structure[f]) face_label[f] = 0;
  }
  return Consolidate(c, obs, face_label, Components(c, face_label));
}

// A small rotation (axis-angle in the camera frame, radians) and translation (world, m).
Pose Perturb(const Pose& p, const Eigen::Matrix<double, 6, 1>& x) {
  Pose out = p;
  const Eigen::Vector3d r = x.head<3>();
  const double angle = r.norm();
  if (angle > 0) {
    out.rotation =
        (p.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(angle, r / angle))).normalized();
  }
  out.position = p.position + x.tail<3>();
  return out;
}

// Along one line of n pixels `stride` apart: marks in `out` the pixels within `band` of a pixel
// marked in `in`.
void DilateLine(const uint8_t* in, uint8_t* out, int n, ptrdiff_t stride, int band) {
  for (int i = 0, last = -band - 1; i < n; ++i) {
    if (in[i * stride]) last = i;
    if (i - last <= band) out[i * stride] = 1;
  }
  for (int i = n - 1, last = n + band; i >= 0; --i) {
    if (in[i * stride]) last = i;
    if (last - i <= band) out[i * stride] = 1;
  }
}

// Marks the pixels within `band` (Chebyshev distance) of a marked pixel: rows, then columns.
std::vector<uint8_t> Dilate(const std::vector<uint8_t>& marked, int width, int height, int band) {
  std::vector<uint8_t> rows(marked.size(), 0), out(marked.size(), 0);
  for (int y = 0; y < height; ++y) {
    const size_t row = static_cast<size_t>(y) * width;
    DilateLine(&marked[row], &rows[row], width, 1, band);
  }
  for (int x = 0; x < width; ++x) DilateLine(&rows[x], &out[x], height, width, band);
  return out;
}

}  // namespace

// A point of the mesh near an edge of the labels, with the class of the object it lies on.
struct PoseSample {
  Eigen::Vector3d point;
  int cls;
  int object;  // −1: background
};

// Samples for refining a panorama's pose: the pixels near an edge of either label image, the
// mesh's (cast from the registered pose) or the panorama's (elsewhere a small change of pose
// changes nothing), as 3D points with the class of the object they lie on.
std::vector<PoseSample> EdgeSamples(const RaycastScene& scene, const Pose& registered,
                                    const CameraModel& model, const std::vector<int>& face_class,
                                    const std::vector<int>& face_object,
                                    const std::vector<int>& pixel_class) {
  const int width = model.width(), height = model.height();
  const size_t n = static_cast<size_t>(width) * height;
  SG3D_CHECK(pixel_class.size() == n, "pixel classes of another size");
  const bool wraps = !model.is_pinhole();  // a panorama's right edge meets its left
  std::vector<RayHit> hits(n);
  scene.FirstHitsImage(registered, model, hits.data());
  SG3D_CHECK(face_class.size() == face_object.size(), "face classes and objects differ in size");
  std::vector<int> mesh_class(n, 0), mesh_object(n, -1);
  for (size_t i = 0; i < n; ++i) {
    if (hits[i].face != kInvalidFace && hits[i].face < face_class.size()) {
      mesh_class[i] = face_class[hits[i].face];
      mesh_object[i] = face_object[hits[i].face];
    }
  }
  std::vector<uint8_t> edge(n, 0);
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      const size_t r =
          static_cast<size_t>(y) * width + (wraps ? (x + 1) % width : std::min(x + 1, width - 1));
      const size_t d = y + 1 < height ? i + width : i;
      edge[i] = mesh_class[i] != mesh_class[r] || mesh_class[i] != mesh_class[d] ||
                pixel_class[i] != pixel_class[r] || pixel_class[i] != pixel_class[d];
    }
  }
  const std::vector<uint8_t> near = Dilate(edge, width, height, std::max(2, width / 512));
  std::vector<PoseSample> samples;
  for (int y = 0; y < height; ++y) {
    for (int x = 0; x < width; ++x) {
      const size_t i = static_cast<size_t>(y) * width + x;
      if (!near[i] || hits[i].face == kInvalidFace) continue;
      const Eigen::Vector3d ray = model.PixelToRay(x + 0.5, y + 0.5);
      samples.push_back({registered.ToWorld(ray * hits[i].t), mesh_class[i], mesh_object[i]});
    }
  }
  // At most kMaxSamples, evenly strided: the agreement is a share, and the search evaluates it
  // a few hundred times.
  constexpr size_t kMaxSamples = 40000;
  if (samples.size() > kMaxSamples) {
    const double stride = static_cast<double>(samples.size()) / kMaxSamples;
    for (size_t k = 0; k < kMaxSamples; ++k) samples[k] = samples[static_cast<size_t>(k * stride)];
    samples.resize(kMaxSamples);
  }
  return samples;
}

MvcPose RefinePose(const RaycastScene& scene, const Pose& registered, const CameraModel& model,
                   const std::vector<int>& face_class, const std::vector<int>& face_object,
                   const std::vector<int>& pixel_class, const MvcOptions& options) {
  const int width = model.width(), height = model.height();
  const std::vector<PoseSample> samples =
      EdgeSamples(scene, registered, model, face_class, face_object, pixel_class);
  MvcPose result;
  result.refined = registered;
  result.samples = samples.size();
  // Evidence to align against: the outlines of at least kMinObjects objects in view, each with
  // kMinObjectSamples samples. Without it the search fits the pose to the panorama's instances
  // alone (on a real scan with no object yet it moved an exact pose by 0.28° and 10 cm).
  constexpr int kMinObjects = 2;
  constexpr size_t kMinObjectSamples = 100;
  {
    std::map<int, size_t> per_object_samples;
    for (const PoseSample& s : samples) {
      if (s.object >= 0) ++per_object_samples[s.object];
    }
    int objects = 0;
    for (const auto& [object, n] : per_object_samples) objects += n >= kMinObjectSamples;
    if (objects < kMinObjects) return result;
  }
  // Agreement of a pose: the share of samples whose pixel in the panorama shows their class.
  auto agrees = [&](const Eigen::Matrix3d& rt, const Pose& pose, const PoseSample& s) {
    Eigen::Vector2d px;
    if (!model.RayToPixel(rt * (s.point - pose.position), &px)) return false;  // out of view
    const int x = std::min(width - 1, std::max(0, static_cast<int>(px.x())));
    const int y = std::min(height - 1, std::max(0, static_cast<int>(px.y())));
    return pixel_class[static_cast<size_t>(y) * width + x] == s.cls;
  };
  auto agreement = [&](const Pose& pose) {
    const Eigen::Matrix3d rt = pose.rotation.conjugate().toRotationMatrix();
    const size_t agree = tbb::parallel_reduce(
        tbb::blocked_range<size_t>(0, samples.size(), 2048), size_t{0},
        [&](const tbb::blocked_range<size_t>& r, size_t acc) {
          for (size_t s = r.begin(); s < r.end(); ++s) acc += agrees(rt, pose, samples[s]);
          return acc;
        },
        std::plus<size_t>());
    return static_cast<double>(agree) / samples.size();
  };
  // Per object, how many of its samples agree.
  auto per_object = [&](const Pose& pose) {
    const Eigen::Matrix3d rt = pose.rotation.conjugate().toRotationMatrix();
    std::map<int, std::pair<size_t, size_t>> out;  // object → (agreeing, samples)
    for (const PoseSample& s : samples) {
      if (s.object < 0) continue;
      auto& o = out[s.object];
      o.first += agrees(rt, pose, s);
      ++o.second;
    }
    return out;
  };
  // Pattern search: try ± step on each of the six parameters, move to the best improvement of
  // at least kMinStepGain, halve the steps when there is none; within the options' bounds on
  // the correction.
  constexpr double kMinStepGain = 0.0005;
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  const double max_rot = options.max_refine_deg * M_PI / 180.0;
  double rot_step = 0.25 * M_PI / 180.0, pos_step = 0.02;  // radians, m
  const double min_rot_step = 0.02 * M_PI / 180.0;
  // A correction must buy agreement beyond a prior on its size, kPrior per squared σ of the
  // expected registration error: one several σ large must buy a lot (docs/MVC.md). The search
  // itself is not penalised, so that a correction it keeps is not shrunk.
  constexpr double kPrior = 0.003;
  const double sigma_rot = options.registration_sigma_deg * M_PI / 180.0;
  auto objective = [&](const Eigen::Matrix<double, 6, 1>& t, double a) {
    return a - kPrior * (t.head<3>().squaredNorm() / (sigma_rot * sigma_rot) +
                         t.tail<3>().squaredNorm() /
                             (options.registration_sigma_m * options.registration_sigma_m));
  };
  result.agreement_before = agreement(registered);
  double best = result.agreement_before;
  while (rot_step >= min_rot_step) {
    Eigen::Matrix<double, 6, 1> best_x = x;
    for (int k = 0; k < 6; ++k) {
      for (double sign : {-1.0, 1.0}) {
        Eigen::Matrix<double, 6, 1> t = x;
        t[k] += sign * (k < 3 ? rot_step : pos_step);
        if (t.head<3>().norm() > max_rot || t.tail<3>().norm() > options.max_refine_m) continue;
        const double a = agreement(Perturb(registered, t));
        if (a > best + kMinStepGain) {
          best = a;
          best_x = t;
        }
      }
    }
    if (best_x == x) {
      rot_step /= 2;
      pos_step /= 2;
    } else {
      x = best_x;
    }
  }
  // A small gain is what the search finds on any pose, a right one included (the maximum of
  // many noisy evaluations): keep the registered pose unless the refined one is clearly better.
  if (objective(x, best) - result.agreement_before < options.min_refine_gain) {
    result.agreement_after = result.agreement_before;
    return result;
  }
  // A misregistration moves every object's outline the same way, so the right correction
  // improves most objects; one that improves some at the others' expense fits the detector's
  // errors. Kept only when the objects (by samples) that improve outweigh those that worsen
  // two to one.
  const Pose refined = Perturb(registered, x);
  size_t better = 0, worse = 0;
  const auto before = per_object(registered), after = per_object(refined);
  for (const auto& [object, b] : before) {
    const size_t a = after.at(object).first;
    if (a > b.first) better += b.second;
    if (a < b.first) worse += b.second;
  }
  if (better == 0 || better < 2 * worse) {
    result.agreement_after = result.agreement_before;
    return result;
  }
  result.refined = refined;
  result.agreement_after = best;
  result.rotation_deg = x.head<3>().norm() * 180.0 / M_PI;
  result.translation_m = x.tail<3>().norm();
  return result;
}

namespace {

// The depth samples' rays from the camera centre under `pose`, and what they meet: per point,
// the mesh point along its ray and that face's normal (facing the camera); hit false where the
// ray meets nothing.
struct DepthPairs {
  std::vector<Eigen::Vector3d> point, mesh_point, normal;  // world frame
  std::vector<bool> hit;
};

DepthPairs PairDepth(const RaycastScene& scene, const Mesh& mesh, const Pose& pose,
                     const std::vector<Eigen::Vector3f>& points) {
  const Eigen::Vector3d c = pose.position;
  std::vector<Ray> rays(points.size());
  DepthPairs out;
  out.point.resize(points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    out.point[i] = pose.rotation * points[i].cast<double>() + c;
    rays[i].origin = c.cast<float>();
    rays[i].direction = (out.point[i] - c).cast<float>();  // t = 1 at the depth's point
  }
  std::vector<RayHit> hits(rays.size());
  scene.FirstHits(rays.data(), rays.size(), hits.data());
  out.mesh_point.resize(points.size());
  out.normal.resize(points.size());
  out.hit.assign(points.size(), false);
  for (size_t i = 0; i < points.size(); ++i) {
    if (hits[i].face == kInvalidFace) continue;
    const Eigen::Vector3d d = out.point[i] - c;
    out.mesh_point[i] = c + static_cast<double>(hits[i].t) * d;
    Eigen::Vector3d n = mesh.FaceNormal(hits[i].face);
    if (n.dot(d) > 0) n = -n;
    out.normal[i] = n;
    out.hit[i] = true;
  }
  return out;
}

// Share of the points within 5 cm of the mesh along their rays.
double DepthAgreement(const DepthPairs& p) {
  size_t near = 0;
  for (size_t i = 0; i < p.point.size(); ++i) {
    near += p.hit[i] && (p.mesh_point[i] - p.point[i]).norm() <= 0.05;
  }
  return p.point.empty() ? 0.0 : static_cast<double>(near) / static_cast<double>(p.point.size());
}

}  // namespace

MvcPose RefinePoseByDepth(const RaycastScene& scene, const Mesh& mesh, const Pose& registered,
                          const std::vector<Eigen::Vector3f>& points, const MvcOptions& options) {
  MvcPose result;
  result.refined = registered;
  result.by_depth = true;
  result.samples = points.size();
  result.agreement_before = result.agreement_after =
      DepthAgreement(PairDepth(scene, mesh, registered, points));
  if (points.size() < 100) return result;  // too few to fix six parameters against
  Pose pose = registered;
  for (int iteration = 0; iteration < 15; ++iteration) {
    const DepthPairs p = PairDepth(scene, mesh, pose, points);
    const double gate = iteration < 2 ? 0.10 : 0.05;  // m: pairs farther apart are not one point
    // Linearised about the camera centre c: x' = c + (x − c) + ω × (x − c) + τ; the residual
    // along the mesh's normal, r = (m − x)·n = [(x − c) × n]·ω + n·τ.
    Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
    Eigen::Matrix<double, 6, 1> b = Eigen::Matrix<double, 6, 1>::Zero();
    size_t used = 0;
    for (size_t i = 0; i < points.size(); ++i) {
      if (!p.hit[i] || (p.mesh_point[i] - p.point[i]).norm() > gate) continue;
      Eigen::Matrix<double, 6, 1> j;
      j.head<3>() = (p.point[i] - pose.position).cross(p.normal[i]);
      j.tail<3>() = p.normal[i];
      a += j * j.transpose();
      b += j * (p.mesh_point[i] - p.point[i]).dot(p.normal[i]);
      ++used;
    }
    if (used < 100) break;
    const Eigen::Matrix<double, 6, 1> x = a.ldlt().solve(b);
    if (!x.allFinite()) break;
    const Eigen::Vector3d omega = x.head<3>();
    const Eigen::Quaterniond turn =
        omega.norm() > 0 ? Eigen::Quaterniond(Eigen::AngleAxisd(omega.norm(), omega.normalized()))
                         : Eigen::Quaterniond::Identity();
    pose.rotation = (turn * pose.rotation).normalized();
    pose.position += x.tail<3>();
    if (omega.norm() < 1e-6 && x.tail<3>().norm() < 1e-5) break;  // 0.00006°, 0.01 mm
  }
  const double rotation_deg = pose.rotation.angularDistance(registered.rotation) * 180.0 / M_PI;
  const double translation_m = (pose.position - registered.position).norm();
  const double after = DepthAgreement(PairDepth(scene, mesh, pose, points));
  if (rotation_deg > options.max_refine_deg || translation_m > options.max_refine_m ||
      !(after > result.agreement_before)) {
    return result;
  }
  result.refined = pose;
  result.rotation_deg = rotation_deg;
  result.translation_m = translation_m;
  result.agreement_after = after;
  return result;
}

size_t MvcPasses(const MvcOptions& options) {
  return 2 + 2 * static_cast<size_t>(options.mode == "full" ? options.refine_rounds : 0);
}

MvcResult MultiViewConsistency(const Mesh& mesh, const std::vector<MvcPanorama>& panoramas,
                               const MvcOptions& options, Progress* progress) {
  options.Check();
  const Context c(mesh, panoramas, options);
  std::vector<Pose> poses;
  for (const auto& p : panoramas) poses.push_back(p.world_from_camera);
  MvcResult result;
  // Posed RGB-D frames first: each pose refined by its depth against the mesh (needing no
  // object), and kept through the rounds below.
  std::vector<std::optional<MvcPose>> by_depth(panoramas.size());
  const int rounds = options.mode == "full" ? options.refine_rounds : 0;
  if (options.RefinesByDepth()) {
    for (size_t p = 0; p < panoramas.size(); ++p) {
      if (panoramas[p].depth_points.empty()) continue;
      by_depth[p] = RefinePoseByDepth(c.scene, mesh, panoramas[p].world_from_camera,
                                      panoramas[p].depth_points, options);
      poses[p] = by_depth[p]->refined;
    }
  }

  // Steps 1–8 from the registered poses (RGB-D frames' refined by depth); each refinement round
  // (9) refines every other pose against the objects found and labels again from the refined
  // poses.
  Pieces pieces = Label(c, poses, progress);
  result.structure = c.structure_classes;
  std::vector<uint32_t> instance;
  for (int round = 0; round < rounds; ++round) {
    std::vector<int> face_class(mesh.NumFaces(), 0), face_object(mesh.NumFaces(), -1);
    for (size_t k = 0; k < pieces.objects.size(); ++k) {
      for (uint32_t f : pieces.objects[k].faces) {
        face_class[f] = c.label_of.at(pieces.objects[k].cls);
        face_object[f] = static_cast<int>(k);
      }
    }
    result.poses.assign(panoramas.size(), {});
    for (size_t p = 0; p < panoramas.size(); ++p) {
      const MvcPanorama& pano = panoramas[p];
      if (by_depth[p]) {  // refined by depth already
        result.poses[p] = *by_depth[p];
        if (progress) progress->Add();
        continue;
      }
      PaintInstances(pano, &instance);
      std::vector<int> pixel_class(instance.size(), 0);
      for (size_t i = 0; i < instance.size(); ++i) {
        if (instance[i]) pixel_class[i] = c.instance_label[p][instance[i] - 1];
      }
      // Every round starts from the registered pose: the bound holds against it, and a round on
      // better objects need not undo the last one's mistakes.
      result.poses[p] = RefinePose(c.scene, pano.world_from_camera, pano.Model(), face_class,
                                   face_object, pixel_class, options);
      poses[p] = result.poses[p].refined;
      if (progress) progress->Add();
    }
    pieces = Label(c, poses, progress);
  }
  result.objects = std::move(pieces.objects);
  result.rejected = std::move(pieces.rejected);
  std::vector<int> face_object(mesh.NumFaces(), -1);
  for (size_t k = 0; k < result.objects.size(); ++k) {
    for (uint32_t f : result.objects[k].faces) face_object[f] = static_cast<int>(k);
  }

  // 10. Back-projection from the (refined) poses: each pixel shows the object of the face its ray
  // hits. Casting again (36 ms per panorama) is cheaper than keeping every panorama's hits from
  // step 1 (8 MB each).
  result.projected.resize(panoramas.size());
  for (size_t p = 0; p < panoramas.size(); ++p) {
    const MvcPanorama& pano = panoramas[p];
    const std::vector<uint32_t> labels = c.scene.LabelImage(poses[p], pano.Model(), face_object);
    for (auto& [label, rle] : EncodeLabels(labels.data(), pano.height, pano.width)) {
      result.projected[p].emplace_back(static_cast<int>(label) - 1, std::move(rle));
    }
    if (progress) progress->Add();
  }
  return result;
}

}  // namespace sg3d
