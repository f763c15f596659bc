// The real detector: the tfjs graph read into OpenCV DNN, on Debian's darknet photos, and the
// mesh masks cut from its boxes. Needs scripts/fetch-models (make test runs it) and the darknet
// package (scripts/install-deps).
#include "detect/centernet.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "detect/centernet_detector.h"
#include "raycast/raycast_scene.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

using nlohmann::json;

const char kPhotos[] = "/usr/share/darknet/data/";

bool Finds(const json& dets, const std::string& cls, double min_score) {
  for (const auto& d : dets) {
    if (d["class"] == cls && d["score"].get<double>() >= min_score) return true;
  }
  return false;
}

TEST(CenterNet, FindsTheDogAndThePersonInDarknetPhotos) {
  auto dog = testing::RunSg3d(std::string("detect ") + kPhotos + "dog.jpg --json");
  ASSERT_EQ(dog.exit_code, 0) << dog.err;
  const json d = json::parse(dog.out);
  EXPECT_TRUE(Finds(d, "dog", 0.3)) << dog.out;
  EXPECT_TRUE(Finds(d, "bicycle", 0.3)) << dog.out;
  auto person = testing::RunSg3d(std::string("detect ") + kPhotos + "person.jpg --json");
  ASSERT_EQ(person.exit_code, 0) << person.err;
  const json p = json::parse(person.out);
  EXPECT_TRUE(Finds(p, "person", 0.5)) << person.out;
  // Boxes are in the image's pixels: the dog photo is 768 × 576.
  for (const auto& det : d) {
    const auto& b = det["bbox"];
    EXPECT_GE(b[0].get<double>(), 0);
    EXPECT_LE(b[0].get<double>() + b[2].get<double>(), 768.0 + 1e-6);
    EXPECT_LE(b[1].get<double>() + b[3].get<double>(), 576.0 + 1e-6);
  }
  auto horses = testing::RunSg3d(std::string("detect ") + kPhotos + "horses.jpg --json");
  EXPECT_TRUE(Finds(json::parse(horses.out), "horse", 0.5)) << horses.out;
}

TEST(CenterNet, MissingModelFilesAreNamed) {
  testing::TempDir dir;
  try {
    CenterNet net(dir.path());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("centernet.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("fetch-models"), std::string::npos) << e.what();
  }
  auto r = testing::RunSg3d("detect " + dir / "none.jpg");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("none.jpg"), std::string::npos);
}

// A box in front of a wall: the mask cut from a box around it is the object, not the wall.
TEST(DepthLayerMask, KeepsTheObjectNotTheWallBehind) {
  Mesh m = testing::BoxMesh({-0.5, -0.5, 2.0}, {0.5, 0.5, 2.6});  // the object, faces 0..11
  m.Append(testing::BoxMesh({-4, -4, 6}, {4, 4, 6.2}));           // a wall behind it
  const RaycastScene scene(m);
  const Pose pano;  // at the origin, looking along +z
  const FrameSpec spec{0, 0, 90, 200};
  Detection box;  // generous: the object covers the middle ~50 px
  box.bbox_x = 40;
  box.bbox_y = 40;
  box.bbox_w = 120;
  box.bbox_h = 120;
  const auto mask = DepthLayerMask(scene, pano, spec, box, {});
  ASSERT_TRUE(mask.has_value());
  const auto bits = DecodeMask(*mask);
  std::vector<RayHit> hits(200 * 200);
  scene.FirstHitsImage(Pose{}, spec.Model(), hits.data());
  size_t agree = 0, object = 0;
  for (int i = 0; i < 200 * 200; ++i) {
    const bool truth = hits[i].face < 12;
    object += truth;
    agree += (truth == (bits[i] != 0));
  }
  EXPECT_GT(object, 1000u);
  EXPECT_EQ(agree, 200u * 200u);
  // A box that sees no mesh gives no mask (GrabCut takes over in the detector).
  const RaycastScene empty(Mesh{});
  EXPECT_FALSE(DepthLayerMask(empty, pano, spec, box, {}).has_value());
}

}  // namespace
}  // namespace sg3d
