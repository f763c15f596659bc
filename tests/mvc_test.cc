#include "mvc/mvc.h"

#include <gtest/gtest.h>

#include <map>
#include <set>

#include "raycast/raycast_scene.h"

namespace sg3d {
namespace {

constexpr int kW = 256, kH = 128;

// A box [lo, hi] with each side cut into n × n quads (two triangles each), outward-facing.
void AddGridBox(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, int n, int label, Mesh* m,
                std::vector<int>* labels) {
  const Eigen::Vector3d d = hi - lo;
  auto quad = [&](Eigen::Vector3d o, Eigen::Vector3d a, Eigen::Vector3d b) {
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        const uint32_t base = static_cast<uint32_t>(m->NumVertices());
        for (const auto& p : {o + a * (double(i) / n) + b * (double(j) / n),
                              o + a * (double(i + 1) / n) + b * (double(j) / n),
                              o + a * (double(i + 1) / n) + b * (double(j + 1) / n),
                              o + a * (double(i) / n) + b * (double(j + 1) / n)}) {
          for (int k = 0; k < 3; ++k) m->vertices.push_back(static_cast<float>(p[k]));
        }
        m->faces.insert(m->faces.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
        labels->push_back(label);
        labels->push_back(label);
      }
    }
  };
  const Eigen::Vector3d ex(d.x(), 0, 0), ey(0, d.y(), 0), ez(0, 0, d.z());
  quad(lo, ey, ex);
  quad(hi, -ex, -ey);
  quad(lo, ex, ez);
  quad(hi, -ez, -ex);
  quad(lo, ez, ey);
  quad(hi, -ey, -ez);
}

struct World {
  Mesh mesh;
  std::vector<int> label;  // per face: 0 room, k > 0 object k
  std::unique_ptr<RaycastScene> scene;
  void Finish() { scene = std::make_unique<RaycastScene>(mesh); }
};

// A 10 × 10 × 3 m room, objects given as boxes.
World MakeWorld(const std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>>& boxes) {
  World w;
  AddGridBox({-5, -5, 0}, {5, 5, 3}, 20, 0, &w.mesh, &w.label);
  for (size_t k = 0; k < boxes.size(); ++k) {
    AddGridBox(boxes[k].first, boxes[k].second, 4, static_cast<int>(k + 1), &w.mesh, &w.label);
  }
  w.Finish();
  return w;
}

// What a panorama at `pos` would say if every object k were labelled classes[k − 1]; `extra`
// adds a false instance over a pixel rectangle; `dilate` grows object masks by that many pixels.
MvcPanorama Observe(const World& w, const Eigen::Vector3d& pos,
                    const std::vector<std::string>& classes, int dilate = 0,
                    const std::string& extra = "") {
  MvcPanorama p;
  p.world_from_camera = LevelPose(pos, 0.3);
  p.width = kW;
  p.height = kH;
  std::vector<RayHit> hits(kW * kH);
  w.scene->FirstHitsImage(p.world_from_camera, EquirectangularModel(kW, kH), hits.data());
  std::vector<uint32_t> labels(kW * kH, 0);
  for (int i = 0; i < kW * kH; ++i) {
    if (hits[i].face != kInvalidFace) labels[i] = static_cast<uint32_t>(w.label[hits[i].face]);
  }
  for (int r = 0; r < dilate; ++r) {
    std::vector<uint32_t> grown = labels;
    for (int y = 1; y < kH - 1; ++y) {
      for (int x = 1; x < kW - 1; ++x) {
        if (labels[y * kW + x]) continue;
        for (int q : {-1, 1, -kW, kW}) {
          if (labels[y * kW + x + q]) grown[y * kW + x] = labels[y * kW + x + q];
        }
      }
    }
    labels = grown;
  }
  for (const auto& [k, rle] : EncodeLabels(labels.data(), kH, kW)) {
    p.instances.push_back({classes[k - 1], 0.9, rle});
  }
  if (!extra.empty()) {
    std::vector<uint8_t> mask(kW * kH, 0);
    // On the far wall behind the camera's left shoulder: the other cameras see it closer.
    for (int y = 55; y < 72; ++y) {
      for (int x = 5; x < 25; ++x) {
        if (!labels[y * kW + x]) mask[y * kW + x] = 1;
      }
    }
    p.instances.push_back({extra, 0.95, EncodeMask(mask.data(), kH, kW)});
  }
  return p;
}

std::map<std::string, int> Classes(const MvcResult& r) {
  std::map<std::string, int> n;
  for (const auto& o : r.objects) ++n[o.cls];
  return n;
}

const std::vector<Eigen::Vector3d> kCameras = {
    {-3, -3, 1.5}, {3, -3, 1.5}, {3, 3, 1.5}, {-3, 3, 1.5}};

TEST(Mvc, FaceSeenAsChairThreeTimesAndCouchOnceIsChair) {
  // A low seat: its top, seen by all four cameras, is most of what each camera sees of it.
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 0.25}}});
  std::vector<MvcPanorama> panos;
  for (size_t c = 0; c < kCameras.size(); ++c) {
    panos.push_back(Observe(w, kCameras[c], {c == 2 ? "couch" : "chair"}));
  }
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  EXPECT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 1}}));
}

TEST(Mvc, FalsePositiveSeenFromOneCameraOfFourIsRemoved) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 1}}});
  std::vector<MvcPanorama> panos;
  for (size_t c = 0; c < kCameras.size(); ++c) {
    panos.push_back(Observe(w, kCameras[c], {"chair"}, 0, c == 1 ? "tv" : ""));
  }
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  EXPECT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 1}}));
  // Three background votes against one: the per-face majority of the baseline agrees here.
  MvcOptions none;
  none.mode = "none";
  EXPECT_EQ(Classes(MultiViewConsistency(w.mesh, panos, none)),
            (std::map<std::string, int>{{"chair", 1}}));
}

TEST(Mvc, LabelsLeakingOverTheBoundaryAreCorrected) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 1}}});
  std::vector<MvcPanorama> panos;
  for (size_t c = 0; c < kCameras.size(); ++c) {
    panos.push_back(Observe(w, kCameras[c], {"chair"}, c == 0 ? 4 : 0));
  }
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  ASSERT_EQ(r.objects.size(), 1u);
  size_t room_faces = 0;
  for (uint32_t f : r.objects[0].faces) room_faces += w.label[f] == 0;
  EXPECT_EQ(room_faces, 0u);
}

TEST(Mvc, TwoChairsThatDoNotTouchAreTwoObjects) {
  const World w = MakeWorld({{{-2, -0.5, 0}, {-1, 0.5, 1}}, {{1, -0.5, 0}, {2, 0.5, 1}}});
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"chair", "chair"}));
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  EXPECT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 2}}));
  for (const auto& o : r.objects) {
    std::set<int> truth;
    for (uint32_t f : o.faces) truth.insert(w.label[f]);
    EXPECT_EQ(truth.size(), 1u);  // each object is one chair's faces
  }
}

TEST(Mvc, NearCameraOutweighsTwoFarOnesOnlyWithWeights) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 1}}});
  const std::vector<MvcPanorama> panos = {Observe(w, {-4.5, -4.5, 1.5}, {"chair"}),
                                          Observe(w, {4.5, -4.5, 1.5}, {"chair"}),
                                          Observe(w, {0.0, -1.2, 1.5}, {"couch"})};
  // Faces all three see: 1/d favours the near camera's couch; the baseline counts 2 : 1.
  const MvcResult full = MultiViewConsistency(w.mesh, panos, {});
  MvcOptions none;
  none.mode = "none";
  const MvcResult base = MultiViewConsistency(w.mesh, panos, none);
  EXPECT_TRUE(Classes(full).count("couch"));
  EXPECT_TRUE(Classes(base).count("chair"));
}

TEST(Mvc, BackProjectionAgreesWithTheMesh) {
  const World w = MakeWorld({{{-2, -0.5, 0}, {-1, 0.5, 1}}, {{1, -0.5, 0}, {2, 0.5, 2}}});
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"chair", "refrigerator"}));
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  std::vector<int> face_object(w.mesh.NumFaces(), -1);
  for (size_t k = 0; k < r.objects.size(); ++k) {
    for (uint32_t f : r.objects[k].faces) face_object[f] = static_cast<int>(k);
  }
  for (size_t p = 0; p < panos.size(); ++p) {
    std::vector<int> shown(kW * kH, -1);
    for (const auto& [obj, rle] : r.projected[p]) {
      const auto m = DecodeMask(rle);
      for (int i = 0; i < kW * kH; ++i) {
        if (m[i]) {
          EXPECT_EQ(shown[i], -1);  // projected masks do not overlap
          shown[i] = obj;
        }
      }
    }
    std::vector<RayHit> hits(kW * kH);
    w.scene->FirstHitsImage(panos[p].world_from_camera, EquirectangularModel(kW, kH), hits.data());
    for (int i = 0; i < kW * kH; ++i) {
      const int expected = hits[i].face == kInvalidFace ? -1 : face_object[hits[i].face];
      ASSERT_EQ(shown[i], expected) << "pano " << p << " pixel " << i;
    }
  }
  for (const auto& o : r.objects) {
    EXPECT_GT(o.score, 0.5);
    EXPECT_LE(o.score, 0.9);
  }
}

}  // namespace
}  // namespace sg3d
