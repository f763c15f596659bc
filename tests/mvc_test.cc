#include "mvc/mvc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>

#include "geometry/structure.h"
#include "raycast/raycast_scene.h"
#include "test_support.h"
#include "util/error.h"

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
    p.instances.push_back({classes[k - 1], 0.9, rle, 3});  // as if three frames detected it
  }
  if (!extra.empty()) {
    std::vector<uint8_t> mask(kW * kH, 0);
    // On the far wall behind the camera's left shoulder: the other cameras see it closer.
    for (int y = 55; y < 72; ++y) {
      for (int x = 5; x < 25; ++x) {
        if (!labels[y * kW + x]) mask[y * kW + x] = 1;
      }
    }
    p.instances.push_back({extra, 0.95, EncodeMask(mask.data(), kH, kW), 1});  // one frame's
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

// The evidence rule (docs/MVC.md, "Flukes"): what one panorama alone supports is an object when
// two or more frames detected it, whatever its score (CenterNet's objects score 0.1–0.2), and a
// fluke when one frame did.
TEST(Mvc, OnePanoramaMakesAnObjectFromTwoFramesNotFromOne) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 1}}});
  MvcPanorama p = Observe(w, kCameras[0], {"chair"});
  ASSERT_EQ(p.instances.size(), 1u);
  p.instances[0].score = 0.35;  // a real detector's score
  for (const int frames : {1, 2, 5}) {
    p.instances[0].frames = frames;
    const MvcResult r = MultiViewConsistency(w.mesh, {p}, {});
    if (frames == 1) {
      EXPECT_TRUE(r.objects.empty());
      ASSERT_EQ(r.rejected.size(), 1u);
      EXPECT_EQ(r.rejected[0].rejected, "one panorama, 1 frame below 2 (one fleeting detection)");
    } else {
      ASSERT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 1}})) << frames;
      EXPECT_EQ(r.objects[0].views, 1);
      EXPECT_EQ(r.objects[0].frames, frames);
      EXPECT_NEAR(r.objects[0].score, 0.35 * (1 - std::exp(-0.5)), 1e-9);
    }
  }
  MvcOptions strict;
  strict.min_single_view_frames = 6;
  EXPECT_TRUE(MultiViewConsistency(w.mesh, {p}, strict).objects.empty());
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

// A box's top seen head-on from above as a couch, and at a slant (about 73° from its normal)
// from two sides as a chair. By distance alone the two slanted views outweigh the one above;
// with the angle the frontal view weighs more than both, and the slanted views' instances,
// which lie mostly on the top, follow it in round two.
TEST(Mvc, FrontalViewOutweighsTwoGrazingOnesWithTheAngle) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 0.6}}});
  const std::vector<MvcPanorama> panos = {Observe(w, {0.0, 0.0, 2.6}, {"couch"}),
                                          Observe(w, {-2.0, 0.0, 1.2}, {"chair"}),
                                          Observe(w, {2.0, 0.0, 1.2}, {"chair"})};
  MvcOptions with_angle;
  with_angle.view_weights = "distance-angle";
  const MvcResult angle = MultiViewConsistency(w.mesh, panos, with_angle);
  const MvcResult plain = MultiViewConsistency(w.mesh, panos, {});  // by distance, the default
  EXPECT_EQ(Classes(angle), (std::map<std::string, int>{{"couch", 1}}));
  EXPECT_EQ(Classes(plain), (std::map<std::string, int>{{"chair", 1}}));
}

// With at most one view per face, each face takes its nearest view's label: the near camera's
// couch, which the five far cameras outvote when all of them count (by distance).
TEST(Mvc, OnlyTheStrongestViewsOfAFaceVote) {
  const World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 1}}});
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"chair"}));
  panos.push_back(Observe(w, {0.0, -4.5, 1.5}, {"chair"}));
  panos.push_back(Observe(w, {0.0, -2.0, 1.5}, {"couch"}));
  MvcOptions all, one, six;
  all.view_weights = one.view_weights = six.view_weights = "distance";
  all.max_views_per_face = 0;
  one.max_views_per_face = 1;
  six.max_views_per_face = 6;  // as many as there are panoramas: nothing drops
  const MvcResult r_all = MultiViewConsistency(w.mesh, panos, all);
  const MvcResult r_one = MultiViewConsistency(w.mesh, panos, one);
  const MvcResult r_six = MultiViewConsistency(w.mesh, panos, six);
  EXPECT_EQ(Classes(r_all), (std::map<std::string, int>{{"chair", 1}}));
  EXPECT_TRUE(Classes(r_one).count("couch"));
  ASSERT_EQ(r_six.objects.size(), r_all.objects.size());
  for (size_t k = 0; k < r_all.objects.size(); ++k) {
    EXPECT_EQ(r_six.objects[k].faces, r_all.objects[k].faces);
    EXPECT_EQ(r_six.objects[k].views, r_all.objects[k].views);
  }
}

TEST(Mvc, OptionsRoundTripAndOldRowsVoteByDistanceWithEveryView) {
  MvcOptions o;
  o.view_weights = "distance-angle";
  o.max_views_per_face = 7;
  const MvcOptions back = MvcOptions::FromJson(o.ToJson());
  EXPECT_EQ(back.view_weights, "distance-angle");
  EXPECT_EQ(back.max_views_per_face, 7);
  const MvcOptions old = MvcOptions::FromJson(R"({"mode":"full"})");
  EXPECT_EQ(old.view_weights, "distance");
  EXPECT_EQ(old.max_views_per_face, 0);
  o.view_weights = "angle";
  EXPECT_THROW(o.Check(), Error);
  o.view_weights = "distance-angle";
  o.max_views_per_face = -1;
  EXPECT_THROW(o.Check(), Error);
}

// A chair scanned in two fragments with a 3 cm gap between them is one object: within the
// bridging gap (6 cm) directly; with the gap narrowed to 1 cm, by the panoramas' vote, since
// every panorama sees one instance over both and the smaller could not be a chair by itself.
TEST(Mvc, ThingInTwoFragmentsIsOneObject) {
  World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 0.9}}, {{-0.2, 0.53, 0.6}, {0.0, 0.6, 0.8}}});
  for (int& l : w.label) l = l > 0 ? 1 : 0;  // both fragments are the one thing
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"chair"}));
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  ASSERT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 1}}));
  EXPECT_EQ(r.objects[0].views, 4);
  MvcOptions narrow;
  narrow.bridge_gap_m = 0.01;
  const MvcResult n = MultiViewConsistency(w.mesh, panos, narrow);
  ASSERT_EQ(Classes(n), (std::map<std::string, int>{{"chair", 1}}));
  EXPECT_EQ(n.objects[0].faces, r.objects[0].faces);
  // Two chair-sized halves 3 cm apart, which each could be a chair, stay two at 1 cm.
  World halves =
      MakeWorld({{{-0.5, -0.5, 0}, {0.5, -0.015, 0.9}}, {{-0.5, 0.015, 0}, {0.5, 0.5, 0.9}}});
  for (int& l : halves.label) l = l > 0 ? 1 : 0;
  std::vector<MvcPanorama> seen;
  for (const auto& c : kCameras) seen.push_back(Observe(halves, c, {"chair"}));
  EXPECT_EQ(Classes(MultiViewConsistency(halves.mesh, seen, {})),
            (std::map<std::string, int>{{"chair", 1}}));  // bridged
  EXPECT_EQ(Classes(MultiViewConsistency(halves.mesh, seen, narrow)),
            (std::map<std::string, int>{{"chair", 2}}));
}

// A toilet's tank 5 cm behind its bowl: toilet-sized by itself, so not joined as a fragment, but
// every panorama's toilet instance lies mostly on the bowl, so the tank is the main piece of no
// instance. It joins the bowl rather than being dropped: one toilet with the tank's faces.
TEST(Mvc, PartThatCouldBeWholeButIsNobodysMainPieceJoinsIt) {
  World w = MakeWorld({{{-0.3, -0.4, 0}, {0.3, 0.4, 0.45}}, {{-0.25, 0.45, 0}, {0.25, 0.62, 0.4}}});
  for (int& l : w.label) l = l > 0 ? 1 : 0;
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"toilet"}));
  MvcOptions narrow;
  narrow.bridge_gap_m = 0.01;
  const MvcResult r = MultiViewConsistency(w.mesh, panos, narrow);
  ASSERT_EQ(Classes(r), (std::map<std::string, int>{{"toilet", 1}}));
  // The tank's seen faces (the second box: 6 sides × 4 × 4 cells × 2 triangles; its top alone
  // has 32) are the toilet's; before this rule it kept 7 of them, the rest a rejected piece.
  const uint32_t tank_begin = static_cast<uint32_t>(w.label.size()) - 192;
  EXPECT_GE(std::count_if(r.objects[0].faces.begin(), r.objects[0].faces.end(),
                          [&](uint32_t f) { return f >= tank_begin; }),
            32);
  for (const auto& o : r.rejected) EXPECT_NE(o.cls, "toilet") << o.rejected;
}

// Two chairs 10 cm apart, each its own instance in every panorama, stay two objects.
TEST(Mvc, TwoChairsTenCentimetresApartAreTwo) {
  const World w =
      MakeWorld({{{-0.55, -0.25, 0}, {-0.05, 0.25, 0.9}}, {{0.05, -0.25, 0}, {0.55, 0.25, 0.9}}});
  std::vector<MvcPanorama> panos;
  for (const auto& c : kCameras) panos.push_back(Observe(w, c, {"chair", "chair"}));
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  EXPECT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 2}}));
}

// A flat patch on the floor that one panorama calls a bed is not an object: too small for a bed
// and flat; it is kept, with the reason, among the rejected pieces.
TEST(Mvc, FlatPatchCalledBedFromOneViewIsNotAnObject) {
  World w = MakeWorld({{{-0.5, -0.5, 0}, {0.5, 0.5, 0.9}}});
  const size_t before = w.mesh.NumFaces();
  AddGridBox({2, 2, 0.001}, {2.3, 2.3, 0.002}, 2, 2, &w.mesh, &w.label);  // a 30 cm floor tile
  w.Finish();
  ASSERT_GT(w.mesh.NumFaces(), before);
  std::vector<MvcPanorama> panos;
  for (size_t c = 0; c < kCameras.size(); ++c) {
    panos.push_back(Observe(w, kCameras[c], {"chair", c == 2 ? "bed" : ""}));
    if (c != 2) {  // only the third panorama labels the patch
      auto& inst = panos.back().instances;
      inst.erase(std::remove_if(inst.begin(), inst.end(),
                                [](const MvcInstance& i) { return i.cls.empty(); }),
                 inst.end());
    }
  }
  const MvcResult r = MultiViewConsistency(w.mesh, panos, {});
  EXPECT_EQ(Classes(r), (std::map<std::string, int>{{"chair", 1}}));
  bool bed_rejected = false;
  for (const MvcObject& o : r.rejected) {
    if (o.cls == "bed") {
      bed_rejected = true;
      EXPECT_NE(o.rejected.find("a bed is at least 0.90 m"), std::string::npos) << o.rejected;
      EXPECT_EQ(o.views, 1);
    }
  }
  EXPECT_TRUE(bed_rejected);
}

// A panorama whose registered pose is off by 0.5° is corrected to within 0.1° of the truth, with
// perfect masks of a room with a few objects.
TEST(Mvc, RefinePoseCorrectsHalfADegree) {
  const World w = MakeWorld({{{1.5, -0.5, 0}, {2.5, 0.5, 0.9}},
                             {{-0.5, 1.8, 0}, {0.5, 2.6, 1.9}},
                             {{-2.5, -0.6, 0.5}, {-1.8, 0.6, 1.2}},
                             {{0.4, -2.6, 0}, {1.6, -1.8, 0.5}},
                             {{-1.5, -2.5, 1.6}, {-0.8, -2.3, 2.2}}});
  constexpr int W = 2048, H = 1024;
  const Pose truth = LevelPose({0.1, 0.2, 1.5}, 0.4);
  std::vector<RayHit> hits(W * H);
  w.scene->FirstHitsImage(truth, EquirectangularModel(W, H), hits.data());
  std::vector<int> face_class(w.label.begin(), w.label.end()), pixel_class(W * H, 0);
  std::vector<int> face_object(face_class.size());
  for (size_t f = 0; f < face_class.size(); ++f) face_object[f] = face_class[f] - 1;
  for (int i = 0; i < W * H; ++i) {
    if (hits[i].face != kInvalidFace) pixel_class[i] = w.label[hits[i].face];
  }
  auto angle_deg = [](const Pose& a, const Pose& b) {
    return a.rotation.angularDistance(b.rotation) * 180.0 / M_PI;
  };
  for (const Eigen::Vector3d& axis : {Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(1, 0.5, -0.3)}) {
    Pose registered = truth;
    registered.rotation =
        truth.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(0.5 * M_PI / 180, axis.normalized()));
    ASSERT_NEAR(angle_deg(registered, truth), 0.5, 1e-9);
    const MvcPose r = RefinePose(*w.scene, registered, EquirectangularModel(W, H), face_class,
                                 face_object, pixel_class, {});
    EXPECT_LT(angle_deg(r.refined, truth), 0.1) << axis.transpose();
    EXPECT_LT((r.refined.position - truth.position).norm(), 0.02);
    EXPECT_GT(r.agreement_after, r.agreement_before);
    EXPECT_GT(r.samples, 1000u);
  }
  // The true pose stays where it is.
  const MvcPose same = RefinePose(*w.scene, truth, EquirectangularModel(W, H), face_class,
                                  face_object, pixel_class, {});
  EXPECT_LT(angle_deg(same.refined, truth), 0.05);
}

// With no object to align against, the panorama's instances alone do not move a pose: an empty
// room (every face background) seen with a detection on its wall keeps its exact pose, and so
// does a room with one object (one outline cannot tell rotation from translation).
TEST(Mvc, RefinePoseNeedsObjectsToMove) {
  const World w = MakeWorld({{{1.5, -0.5, 0}, {2.5, 0.5, 0.9}}});
  constexpr int W = 1024, H = 512;
  const Pose truth = LevelPose({0.1, 0.2, 1.5}, 0.4);
  std::vector<int> pixel_class(W * H, 0);
  for (int y = 200; y < 300; ++y) {
    for (int x = 100; x < 260; ++x) pixel_class[y * W + x] = 1;  // a detection, 3D or not
  }
  const std::vector<int> none(w.label.size(), 0), no_object(w.label.size(), -1);
  const MvcPose empty =
      RefinePose(*w.scene, truth, EquirectangularModel(W, H), none, no_object, pixel_class, {});
  EXPECT_EQ(empty.refined.rotation.coeffs(), truth.rotation.coeffs());
  EXPECT_EQ(empty.refined.position, truth.position);
  EXPECT_EQ(empty.rotation_deg, 0.0);
  EXPECT_EQ(empty.translation_m, 0.0);

  std::vector<int> one_class(w.label.begin(), w.label.end()), one_object(w.label.size());
  for (size_t f = 0; f < one_class.size(); ++f) one_object[f] = one_class[f] - 1;
  const MvcPose one = RefinePose(*w.scene, truth, EquirectangularModel(W, H), one_class, one_object,
                                 pixel_class, {});
  EXPECT_EQ(one.refined.position, truth.position);
  EXPECT_EQ(one.translation_m, 0.0);
}

// A posed RGB-D frame's depth fixes its pose against the mesh: from a pinhole view of a
// furnished room, depth samples cast from the true pose bring a registered pose off by 1° and
// 5 cm back to it; a correction beyond the bounds, or too few samples, leaves the registered
// pose as it was.
TEST(Mvc, RefinePoseByDepthBringsAnRgbdFrameBack) {
  const World w = MakeWorld({{{1.5, -0.5, 0}, {2.5, 0.5, 0.9}},
                             {{-0.5, 1.8, 0}, {0.5, 2.6, 1.9}},
                             {{0.4, -2.6, 0}, {1.6, -1.8, 0.5}}});
  const Pose truth = LevelPose({0.1, 0.2, 1.5}, 0.4);
  const PinholeModel lens(160, 120, 120, 120, 80, 60);
  std::vector<RayHit> hits(160 * 120);
  w.scene->FirstHitsImage(truth, lens, hits.data());
  std::vector<Eigen::Vector3f> points;  // the depth image's samples, camera frame
  for (int y = 0; y < 120; y += 2) {
    for (int x = 0; x < 160; x += 2) {
      const RayHit& h = hits[y * 160 + x];
      if (h.face != kInvalidFace) {
        points.push_back((lens.PixelToRay(x + 0.5, y + 0.5) * h.t).cast<float>());
      }
    }
  }
  ASSERT_GT(points.size(), 4000u);
  Pose registered = truth;
  registered.rotation =
      truth.rotation * Eigen::Quaterniond(Eigen::AngleAxisd(
                           1.0 * M_PI / 180, Eigen::Vector3d(1, 2, -1).normalized()));
  registered.position += Eigen::Vector3d(0.03, -0.04, 0.0);
  const MvcPose r = RefinePoseByDepth(*w.scene, w.mesh, registered, points, {});
  EXPECT_TRUE(r.by_depth);
  EXPECT_LT(r.refined.rotation.angularDistance(truth.rotation) * 180 / M_PI, 0.02);
  EXPECT_LT((r.refined.position - truth.position).norm(), 0.002);
  EXPECT_NEAR(r.rotation_deg, 1.0, 0.05);
  EXPECT_NEAR(r.translation_m, 0.05, 0.005);
  EXPECT_GT(r.agreement_after, 0.99);
  EXPECT_LT(r.agreement_before, r.agreement_after);
  EXPECT_EQ(r.samples, points.size());
  // Bounded: a frame 3° off (beyond max_refine_deg, 2°) keeps its registered pose.
  Pose far = truth;
  far.rotation = truth.rotation *
                 Eigen::Quaterniond(Eigen::AngleAxisd(3.0 * M_PI / 180, Eigen::Vector3d::UnitZ()));
  const MvcPose bounded = RefinePoseByDepth(*w.scene, w.mesh, far, points, {});
  EXPECT_EQ(bounded.refined.rotation.coeffs(), far.rotation.coeffs());
  EXPECT_EQ(bounded.rotation_deg, 0.0);
  MvcOptions wide;
  wide.max_refine_deg = 5;
  EXPECT_LT(RefinePoseByDepth(*w.scene, w.mesh, far, points, wide)
                    .refined.rotation.angularDistance(truth.rotation) *
                180 / M_PI,
            0.02);
  // Too few samples to fix six parameters: nothing moves.
  const std::vector<Eigen::Vector3f> few(points.begin(), points.begin() + 50);
  EXPECT_EQ(RefinePoseByDepth(*w.scene, w.mesh, registered, few, {}).refined.position,
            registered.position);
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

// A room of 5 × 4 × 2.6 m with what the rule must tell apart: the large surfaces, a strip of
// wall from floor to ceiling too small to be large, a wardrobe's side that stops short of the
// ceiling, a table top, and a platform 0.4 m up.
TEST(Structure, ClassesOfARoom) {
  Mesh m;
  std::vector<std::pair<size_t, StructureClass>> parts;  // first face of each part, its class
  auto part = [&](StructureClass c) { parts.push_back({m.NumFaces(), c}); };
  using S = StructureClass;
  part(S::kFloor);
  testing::AddQuad(&m, {0, 0, 0}, {5, 0, 0}, {0, 4, 0});  // facing up
  part(S::kCeiling);
  testing::AddQuad(&m, {0, 0, 2.6}, {0, 4, 0}, {5, 0, 0});  // facing down
  part(S::kWall);
  testing::AddWall(&m, 0, 0, 5, 0, 0, 2.6);
  testing::AddWall(&m, 5, 0, 5, 4, 0, 2.6);
  testing::AddWall(&m, 5, 4, 0, 4, 0, 2.6);
  testing::AddWall(&m, 0, 4, 0, 0, 0, 2.6);
  part(S::kWall);  // 0.4 × 2.6 m: 1.04 m², but floor to ceiling
  testing::AddQuad(&m, {2.5, 2.0, 0}, {0.4, 0, 0}, {0, 0, 2.6});
  part(S::kNone);  // a wardrobe's side, 2 m high
  testing::AddQuad(&m, {1.0, 3.0, 0}, {0, 0.6, 0}, {0, 0, 2.0});
  part(S::kNone);  // a table top
  testing::AddQuad(&m, {3.5, 0.5, 0.75}, {1, 0, 0}, {0, 1, 0});
  part(S::kFloor);  // a platform of 6 m², 0.4 m up
  testing::AddQuad(&m, {0.5, 0.5, 0.4}, {3, 0, 0}, {0, 2, 0});
  parts.push_back({m.NumFaces(), S::kNone});
  std::vector<bool> core;
  const std::vector<StructureClass> c = StructureClasses(m, &core);
  ASSERT_EQ(c.size(), m.NumFaces());
  const std::vector<bool> structure = StructureFaces(m);
  for (size_t k = 0; k + 1 < parts.size(); ++k) {
    for (size_t f = parts[k].first; f < parts[k + 1].first; ++f) {
      EXPECT_EQ(c[f], parts[k].second) << "part " << k << ", face " << f;
      // The project stage's structure: all but the storey-high strip.
      EXPECT_EQ(core[f], k != 3 && parts[k].second != S::kNone) << "part " << k;
      EXPECT_EQ(structure[f], core[f]);
    }
  }
  for (int k = 1; k < kStructureClasses; ++k) {
    const auto cls = static_cast<StructureClass>(k);
    EXPECT_EQ(ParseStructureClass(StructureClassName(cls)), cls);
  }
  EXPECT_FALSE(ParseStructureClass("roof"));
  EXPECT_FALSE(ParseStructureClass(""));
}

}  // namespace
}  // namespace sg3d
