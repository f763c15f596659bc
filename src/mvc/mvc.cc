#include "mvc/mvc.h"

#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <unordered_map>

#include "raycast/raycast_scene.h"
#include "util/disjoint_sets.h"
#include "util/error.h"

namespace sg3d {

void MvcOptions::Check() const {
  if (mode != "full" && mode != "none") Fail("--mvc: expected full or none, got '", mode, "'");
  if (!(weld_tolerance_m > 0 && weld_tolerance_m < 0.1)) {
    Fail("mvc: weld tolerance must be in (0, 0.1) m");
  }
  if (!(bridge_gap_m >= 0 && bridge_gap_m < 1)) Fail("mvc: bridge gap must be in [0, 1) m");
  if (!(min_object_area_m2 >= 0)) Fail("mvc: min object area must be >= 0");
}

std::string MvcOptions::ToJson() const {
  return nlohmann::json{{"mode", mode},
                        {"weld_tolerance_m", weld_tolerance_m},
                        {"bridge_gap_m", bridge_gap_m},
                        {"min_object_area_m2", min_object_area_m2}}
      .dump();
}

namespace {

// What one panorama says about one face: the instance most of its pixels on the face belong to
// (0: background), and the camera-to-face-centre distance.
struct Observation {
  uint32_t face;
  uint32_t pano;
  uint32_t instance;  // 1-based within the panorama, 0 = background
  float distance;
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

}  // namespace

MvcResult MultiViewConsistency(const Mesh& mesh, const std::vector<MvcPanorama>& panoramas,
                               const MvcOptions& options) {
  options.Check();
  const size_t nf = mesh.NumFaces();
  const RaycastScene scene(mesh);
  std::vector<Eigen::Vector3d> centroid(nf);
  std::vector<double> area(nf);
  for (size_t f = 0; f < nf; ++f) {
    centroid[f] = mesh.FaceCentroid(f);
    area[f] = mesh.FaceArea(f);
  }
  // Class names ↔ labels 1..K; 0 is background.
  std::map<std::string, int> label_of;
  std::vector<std::string> names = {""};
  for (const auto& p : panoramas) {
    for (const auto& i : p.instances) {
      if (label_of.emplace(i.cls, static_cast<int>(names.size())).second) names.push_back(i.cls);
    }
  }

  // 1. Visibility and observations: per panorama, per face it sees, its majority instance.
  std::vector<Observation> obs;
  std::vector<RayHit> hits;
  std::vector<uint32_t> pixel_instance;
  for (size_t p = 0; p < panoramas.size(); ++p) {
    const MvcPanorama& pano = panoramas[p];
    hits.resize(static_cast<size_t>(pano.width) * pano.height);
    scene.FirstHitsImage(pano.world_from_camera, EquirectangularModel(pano.width, pano.height),
                         hits.data());
    PaintInstances(pano, &pixel_instance);
    std::vector<std::pair<uint32_t, uint32_t>> pairs;  // (face, instance)
    pairs.reserve(hits.size());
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
      const float d = static_cast<float>((centroid[f] - pano.world_from_camera.position).norm());
      obs.push_back({f, static_cast<uint32_t>(p), best, std::max(d, 1e-3f)});
    }
  }
  auto label_of_obs = [&](const Observation& o) {
    return o.instance == 0 ? 0 : label_of.at(panoramas[o.pano].instances[o.instance - 1].cls);
  };
  const bool weighted = options.mode == "full";

  // 2. Round 1: per-face (weighted) majority over classes and background.
  std::vector<std::tuple<uint32_t, int, float>> votes;
  votes.reserve(obs.size());
  for (const Observation& o : obs) {
    votes.emplace_back(o.face, label_of_obs(o), weighted ? 1.0f / o.distance : 1.0f);
  }
  std::vector<int> face_label = WeightedMajority(nf, &votes);

  // 3. Round 2: each panorama instance's face group takes its most present round-1 label
  // (by area); groups won by background are dropped; the groups vote again.
  if (weighted) {
    std::map<std::pair<uint32_t, uint32_t>, std::map<int, double>> group_votes;
    for (const Observation& o : obs) {
      if (o.instance) group_votes[{o.pano, o.instance}][face_label[o.face]] += area[o.face];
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
      votes.emplace_back(o.face, label, 1.0f / o.distance);
    }
    face_label = WeightedMajority(nf, &votes);
  }

  // 4. 3D connected components over faces of one label: shared (welded) vertices, and gaps up
  // to bridge_gap_m between vertices (scanned meshes are fragmented).
  DisjointSets sets(nf);
  const double cell = std::max(options.bridge_gap_m, options.weld_tolerance_m);
  auto key = [&](const Eigen::Vector3d& v, int dx, int dy, int dz) {
    const int64_t x = static_cast<int64_t>(std::floor(v.x() / cell)) + dx;
    const int64_t y = static_cast<int64_t>(std::floor(v.y() / cell)) + dy;
    const int64_t z = static_cast<int64_t>(std::floor(v.z() / cell)) + dz;
    return (x * 73856093) ^ (y * 19349663) ^ (z * 83492791);
  };
  std::unordered_map<int64_t, std::vector<uint32_t>> grid;  // cell → labelled faces
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_label[f]) continue;
    for (int k = 0; k < 3; ++k) grid[key(mesh.FaceVertex(f, k), 0, 0, 0)].push_back(f);
  }
  const double gap2 = cell * cell;
  for (uint32_t f = 0; f < nf; ++f) {
    if (!face_label[f]) continue;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d v = mesh.FaceVertex(f, k);
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dz = -1; dz <= 1; ++dz) {
            auto it = grid.find(key(v, dx, dy, dz));
            if (it == grid.end()) continue;
            for (uint32_t g : it->second) {
              if (g == f || face_label[g] != face_label[f] || sets.Find(g) == sets.Find(f))
                continue;
              for (int j = 0; j < 3; ++j) {
                if ((mesh.FaceVertex(g, j) - v).squaredNorm() <= gap2) {
                  sets.Union(f, g);
                  break;
                }
              }
            }
          }
        }
      }
    }
  }
  std::map<uint32_t, std::vector<uint32_t>> components;
  for (uint32_t f = 0; f < nf; ++f) {
    if (face_label[f]) components[sets.Find(f)].push_back(f);
  }

  // 5. Objects, scored by the instances that voted for them: the mean instance score weighted
  // by the faces each covered, times (1 − e^(−views / 2)).
  MvcResult result;
  std::vector<int> face_object(nf, -1);
  for (auto& [root, faces] : components) {
    double a = 0;
    for (uint32_t f : faces) a += area[f];
    if (a < options.min_object_area_m2) continue;
    MvcObject obj;
    obj.cls = names[face_label[faces.front()]];
    obj.faces = std::move(faces);
    for (uint32_t f : obj.faces) face_object[f] = static_cast<int>(result.objects.size());
    result.objects.push_back(std::move(obj));
  }
  std::vector<double> score_sum(result.objects.size(), 0), score_n(result.objects.size(), 0);
  std::vector<std::set<uint32_t>> views(result.objects.size());
  for (const Observation& o : obs) {
    const int obj = face_object[o.face];
    if (obj < 0 || !o.instance) continue;
    const MvcInstance& inst = panoramas[o.pano].instances[o.instance - 1];
    if (inst.cls != result.objects[obj].cls) continue;
    score_sum[obj] += inst.score;
    score_n[obj] += 1;
    views[obj].insert(o.pano);
  }
  for (size_t k = 0; k < result.objects.size(); ++k) {
    const double mean = score_n[k] > 0 ? score_sum[k] / score_n[k] : 0.0;
    result.objects[k].score = mean * (1.0 - std::exp(-static_cast<double>(views[k].size()) / 2.0));
  }

  // 6. Back-projection: each pixel shows the object of the face its ray hits. Casting again
  // (36 ms per panorama) is cheaper than keeping every panorama's hits from step 1 (8 MB each).
  result.projected.resize(panoramas.size());
  std::vector<uint32_t> labels;
  for (size_t p = 0; p < panoramas.size(); ++p) {
    const MvcPanorama& pano = panoramas[p];
    hits.resize(static_cast<size_t>(pano.width) * pano.height);
    scene.FirstHitsImage(pano.world_from_camera, EquirectangularModel(pano.width, pano.height),
                         hits.data());
    labels.assign(hits.size(), 0);
    for (size_t i = 0; i < hits.size(); ++i) {
      if (hits[i].face != kInvalidFace && face_object[hits[i].face] >= 0) {
        labels[i] = static_cast<uint32_t>(face_object[hits[i].face] + 1);
      }
    }
    for (auto& [label, rle] : EncodeLabels(labels.data(), pano.height, pano.width)) {
      result.projected[p].emplace_back(static_cast<int>(label) - 1, std::move(rle));
    }
  }
  return result;
}

}  // namespace sg3d
