// The real detector: the tfjs graph read into XNNPACK and into OpenCV DNN, on Debian's darknet
// photos, the two runtimes against each other, its cost by hand, and the mesh masks cut from its
// boxes. Needs scripts/fetch-models (make test runs it) and the darknet
// package (scripts/install-deps).
#include "detect/centernet.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "detect/centernet_detector.h"
#include "detect/centernet_xnnpack.h"
#include "detect/tfjs_graph.h"
#include "framing/image_io.h"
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
  // Several images at once: an object of arrays by file, each the same as alone.
  const std::string dog_path = std::string(kPhotos) + "dog.jpg",
                    horses_path = std::string(kPhotos) + "horses.jpg";
  auto both = testing::RunSg3d("detect " + dog_path + " " + horses_path + " --json");
  ASSERT_EQ(both.exit_code, 0) << both.err;
  const json b = json::parse(both.out);
  ASSERT_EQ(b.size(), 2u);
  EXPECT_EQ(b[dog_path], d);
  EXPECT_EQ(b[horses_path], json::parse(horses.out));
  auto missing = testing::RunSg3d("detect " + dog_path + " /nonexistent/x.jpg");
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_NE(missing.err.find("/nonexistent/x.jpg"), std::string::npos) << missing.err;
}

double BoxIou(const Detection& a, const Detection& b) {
  const double x0 = std::max(a.bbox_x, b.bbox_x), y0 = std::max(a.bbox_y, b.bbox_y);
  const double x1 = std::min(a.bbox_x + a.bbox_w, b.bbox_x + b.bbox_w);
  const double y1 = std::min(a.bbox_y + a.bbox_h, b.bbox_y + b.bbox_h);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  return inter / (a.bbox_w * a.bbox_h + b.bbox_w * b.bbox_h - inter);
}

// The two runtimes build one graph each way (NHWC XNNPACK with the concatenations as placing
// convolutions, NCHW OpenCV): the same detections, to float rounding.
TEST(CenterNet, XnnpackAndOpenCvGiveTheSameDetections) {
  const CenterNet xnn(DefaultCenterNetDir(), CenterNetRuntime::kXnnpack);
  const CenterNet cv(DefaultCenterNetDir(), CenterNetRuntime::kOpenCv);
  size_t compared = 0;
  for (const char* photo : {"dog.jpg", "horses.jpg", "person.jpg", "kite.jpg"}) {
    Image8 image;
    ReadColorImage(std::string(kPhotos) + photo, &image);
    const std::vector<Detection> a = xnn.Detect(image, 0.2), b = cv.Detect(image, 0.2);
    ASSERT_EQ(a.size(), b.size()) << photo;
    for (size_t i = 0; i < a.size(); ++i, ++compared) {
      EXPECT_EQ(a[i].cls, b[i].cls) << photo << " #" << i;
      EXPECT_NEAR(a[i].score, b[i].score, 1e-5) << photo << " #" << i;
      EXPECT_GT(BoxIou(a[i], b[i]), 0.99) << photo << " #" << i;
    }
  }
  EXPECT_GE(compared, 30u);  // 7 + 5 + 7 + 19 at 0.2
  // Concurrent callers get a runtime each and the same answers.
  Image8 dog;
  ReadColorImage(std::string(kPhotos) + "dog.jpg", &dog);
  const std::vector<Detection> alone = xnn.Detect(dog, 0.2);
  std::vector<std::vector<Detection>> side_by_side(4);
  std::vector<std::thread> threads;
  for (auto& out : side_by_side) threads.emplace_back([&] { out = xnn.Detect(dog, 0.2); });
  for (auto& t : threads) t.join();
  for (const auto& out : side_by_side) {
    ASSERT_EQ(out.size(), alone.size());
    for (size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i].score, alone[i].score);
  }
}

// The XNNPACK network against TensorFlow.js itself (scripts/fetch-tfjs, run by make), which
// defines what the graph computes: the same heatmap and box sides, to float rounding, on a
// darknet photo.
TEST(CenterNet, XnnpackMatchesTensorFlowJs) {
  const char* env = std::getenv("SG3D_TFJS_DIR");
  const std::string tfjs =
      env && *env ? env : std::string(std::getenv("HOME")) + "/.cache/sg3d/tfjs";
  ASSERT_TRUE(std::filesystem::exists(tfjs + "/node_modules/@tensorflow/tfjs-core"))
      << tfjs << ": run scripts/fetch-tfjs";
  constexpr int kSide = 512;
  Image8 photo;
  ReadColorImage(std::string(kPhotos) + "dog.jpg", &photo);
  std::string rgb(static_cast<size_t>(kSide) * kSide * 3, '\0');  // nearest resize, BGR → RGB
  std::vector<float> input(rgb.size() + XnnNetwork::kInputPadding);
  for (int y = 0; y < kSide; ++y) {
    for (int x = 0; x < kSide; ++x) {
      for (int c = 0; c < 3; ++c) {
        const uint8_t v = photo.at(x * photo.width / kSide, y * photo.height / kSide, 2 - c);
        rgb[(static_cast<size_t>(y) * kSide + x) * 3 + c] = static_cast<char>(v);
        input[(static_cast<size_t>(y) * kSide + x) * 3 + c] = v;
      }
    }
  }
  testing::TempDir dir;
  const std::string in = dir / "dog.rgb";
  testing::WriteFile(in, rgb);
  const std::string model = DefaultCenterNetDir();
  const auto ref = testing::RunCommand(
      "node " + std::string(SG3D_SOURCE_DIR) + "/tests/tfjs/reference.js " + tfjs + " " + model +
      "/centernet.json " + model + "/centernet.bin 512 tower_0/keypoints,tower_0/wh " + in);
  ASSERT_EQ(ref.exit_code, 0) << ref.err;
  EXPECT_EQ(ref.out, "1x128x128x80\n1x128x128x4\n");
  const tfjs::Graph graph(model + "/centernet.json", model + "/centernet.bin");
  XnnNetwork net(graph, "tower_0/keypoints", "tower_0/wh", kSide);
  net.Run(input.data());
  auto floats = [](const std::string& path) {
    const std::string bytes = testing::ReadFile(path);
    std::vector<float> v(bytes.size() / 4);
    std::memcpy(v.data(), bytes.data(), bytes.size());
    return v;
  };
  const std::vector<float> heat = floats(in + ".0.f32"), boxes = floats(in + ".1.f32");
  ASSERT_EQ(heat.size(), 128u * 128 * 80);
  ASSERT_EQ(boxes.size(), 128u * 128 * 4);
  double heat_diff = 0, box_diff = 0, peak = 0;
  for (size_t i = 0; i < heat.size(); ++i) {
    heat_diff = std::max(heat_diff, double(std::abs(heat[i] - net.heat()[i])));
    peak = std::max(peak, double(heat[i]));
  }
  for (size_t i = 0; i < boxes.size(); ++i) {
    box_diff = std::max(box_diff, double(std::abs(boxes[i] - net.boxes()[i])));
  }
  EXPECT_GT(peak, 0.3);        // the photo's subjects are there
  EXPECT_LT(heat_diff, 1e-5);  // measured 8e-7
  EXPECT_LT(box_diff, 0.02);   // input pixels; measured 0.003
}

// A smaller input (the head's upsampling scaled with it) still sees the photos' subjects, with
// boxes in the image's own pixels.
TEST(CenterNet, SmallerInputFindsTheSameSubjects) {
  const CenterNet small(DefaultCenterNetDir(), CenterNetRuntime::kXnnpack, 384);
  Image8 dog, horses;
  ReadColorImage(std::string(kPhotos) + "dog.jpg", &dog);
  ReadColorImage(std::string(kPhotos) + "horses.jpg", &horses);
  auto has = [](const std::vector<Detection>& ds, const std::string& cls, double score) {
    return std::any_of(ds.begin(), ds.end(),
                       [&](const Detection& d) { return d.cls == cls && d.score >= score; });
  };
  const std::vector<Detection> d = small.Detect(dog, 0.3), h = small.Detect(horses, 0.3);
  EXPECT_TRUE(has(d, "dog", 0.3));
  EXPECT_TRUE(has(d, "bicycle", 0.3));
  EXPECT_TRUE(has(h, "horse", 0.5));
  for (const Detection& x : d) EXPECT_LE(x.bbox_x + x.bbox_w, 768.0 + 1e-6);
}

// Multiply-adds counted from the weights: the stem is a 3 × 3 convolution at stride 2 from 3 to
// 16 channels, so 256 · 256 output pixels × 16 × 3 · 3 · 3. The whole graph is 1.33 G.
TEST(CenterNet, CostCountsMultiplyAddsFromTheWeights) {
  const CenterNet net(DefaultCenterNetDir());
  double total = 0, stem = -1, depthwise = 0;
  for (const CenterNet::LayerCost& c : net.Cost()) {
    total += c.mult_adds;
    if (c.type == "Convolution 3x3") stem = c.mult_adds;
    if (c.type == "Convolution depthwise") depthwise = c.mult_adds;
  }
  EXPECT_EQ(stem, 256.0 * 256 * 16 * 3 * 3 * 3);
  EXPECT_GT(depthwise, 0);
  EXPECT_GT(total, 1.2e9);
  EXPECT_LT(total, 1.5e9);
}

TEST(CenterNet, RuntimeAndInputOptionsAreChecked) {
  EXPECT_EQ(ParseCenterNetRuntime("opencv"), CenterNetRuntime::kOpenCv);
  EXPECT_THROW(ParseCenterNetRuntime("cuda"), Error);
  EXPECT_THROW(CheckCenterNetInput(CenterNetRuntime::kXnnpack, 500), Error);  // not 32k
  EXPECT_THROW(CheckCenterNetInput(CenterNetRuntime::kOpenCv, 384), Error);   // fixed 512
  CheckCenterNetInput(CenterNetRuntime::kXnnpack, 384);
  auto r = testing::RunSg3d(std::string("detect ") + kPhotos + "dog.jpg --centernet-input 100");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("--centernet-input"), std::string::npos) << r.err;
  auto o = testing::RunSg3d(std::string("detect ") + kPhotos +
                            "dog.jpg --json --centernet-runtime opencv");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_TRUE(Finds(json::parse(o.out), "dog", 0.3)) << o.out;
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
  // The mask's surface points are the object's front face (z = 2.0 m), every pixel of it.
  std::vector<Eigen::Vector3d> points;
  DepthLayerMask(scene, pano, spec, box, {}, &points);
  EXPECT_EQ(points.size(), object);
  for (const Eigen::Vector3d& p : points) EXPECT_NEAR(p.z(), 2.0, 1e-4);
  // A box that sees no mesh gives no mask (GrabCut takes over in the detector).
  const RaycastScene empty(Mesh{});
  EXPECT_FALSE(DepthLayerMask(empty, pano, spec, box, {}).has_value());
}

// A thin thing on a wall (a tv 4 cm in front of it) under a box that also covers the wall and
// the ceiling: the depth layer alone keeps the wall around the tv (within its depth), the mask
// cut by the structure keeps the tv and nothing else.
TEST(DepthLayerMask, CutByStructureKeepsAThinThingOnAWall) {
  Mesh m = testing::BoxMesh({-0.4, -0.25, 2.96}, {0.4, 0.25, 3.0});  // the tv, faces 0..11
  const Mesh wall = testing::BoxMesh({-4, -3, 3.0}, {4, 1.2, 3.2});  // 8 × 4.2 m: structure
  m.Append(wall);
  const RaycastScene scene(m);
  std::vector<bool> structure(m.NumFaces(), false);
  for (size_t f = 12; f < m.NumFaces(); ++f) structure[f] = true;
  const Pose pano;
  const FrameSpec spec{0, 0, 90, 200};
  Detection box;  // three times the tv's width, four times its height
  box.bbox_x = 60, box.bbox_y = 65, box.bbox_w = 80, box.bbox_h = 70;
  std::vector<RayHit> hits(200 * 200);
  scene.FirstHitsImage(Pose{}, spec.Model(), hits.data());
  auto score = [&](const Rle& mask, size_t* tv, size_t* extra) {
    const auto bits = DecodeMask(mask);
    *tv = *extra = 0;
    for (int i = 0; i < 200 * 200; ++i) {
      if (!bits[i]) continue;
      (hits[i].face < 12 ? *tv : *extra) += 1;
    }
  };
  size_t tv_pixels = 0;
  for (const RayHit& h : hits) tv_pixels += h.face < 12;
  ASSERT_GT(tv_pixels, 300u);
  size_t tv = 0, extra = 0;
  score(*DepthLayerMask(scene, pano, spec, box, {}), &tv, &extra);
  EXPECT_GT(extra, tv_pixels);  // the layer alone spills over the wall
  score(*DepthLayerMask(scene, pano, spec, box, {}, nullptr, &structure), &tv, &extra);
  EXPECT_EQ(tv, tv_pixels);
  EXPECT_EQ(extra, 0u);
  // A box on the bare wall: nothing but structure, no mask.
  box.bbox_x = 5, box.bbox_y = 5, box.bbox_w = 30, box.bbox_h = 30;
  bool only_structure = false;
  EXPECT_FALSE(
      DepthLayerMask(scene, pano, spec, box, {}, nullptr, &structure, &only_structure).has_value());
  EXPECT_TRUE(only_structure);
  // A box that sees no mesh at all is not "only structure" (GrabCut takes over there).
  const RaycastScene empty(Mesh{});
  EXPECT_FALSE(
      DepthLayerMask(empty, pano, spec, box, {}, nullptr, &structure, &only_structure).has_value());
  EXPECT_FALSE(only_structure);
}

// A regular grid of points over [x0, x1] × [y0, y1] × [z0, z1] (one of the three flat).
std::vector<Eigen::Vector3d> Patch(Eigen::Vector3d lo, Eigen::Vector3d hi) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i <= 20; ++i) {
    for (int j = 0; j <= 20; ++j) {
      for (int k = 0; k <= 20; ++k) {
        const Eigen::Vector3d t(i / 20.0, j / 20.0, k / 20.0);
        const Eigen::Vector3d p = lo + (hi - lo).cwiseProduct(t);
        if (out.empty() || (p - out.back()).norm() > 0) out.push_back(p);
      }
    }
  }
  return out;
}

// Trust from geometry: the surface in a box must be able to be its class's object.
TEST(GeometryProblem, DropsWallFridgesFloorBedsAndTinyBeds) {
  const std::vector<double> floors{0.0};
  const auto door = Patch({0, 0, 0.5}, {0.7, 0, 1.8});  // 0.7 × 1.3 m, vertical, flat
  // The plane goes on around the box: a wall, not a refrigerator.
  const auto wall_around = Patch({-0.3, 0, 0.2}, {1.0, 0, 2.1});
  EXPECT_NE(GeometryProblem("refrigerator", door, wall_around, floors).find("larger flat"),
            std::string::npos);
  EXPECT_EQ(GeometryProblem("tv", door, wall_around, floors), "");  // a tv may be flat on a wall
  // Around the box the wall is 0.6 m behind: the door of a refrigerator standing there.
  const auto wall_behind = Patch({-0.3, 0.6, 0.2}, {1.0, 0.6, 2.1});
  EXPECT_EQ(GeometryProblem("refrigerator", door, wall_behind, floors), "");
  const auto floor = Patch({0, 0, 0.01}, {2, 1.5, 0.01});
  EXPECT_NE(GeometryProblem("bed", floor, {}, floors).find("the floor"), std::string::npos);
  const auto mattress = Patch({0, 0, 0.55}, {2, 1.5, 0.55});  // the same, 0.55 m up
  EXPECT_EQ(GeometryProblem("bed", mattress, {}, floors), "");
  EXPECT_EQ(GeometryProblem("bed", floor, {}, {}), "");      // no storey known: kept
  const auto cushion = Patch({0, 0, 0.4}, {0.3, 0.3, 0.6});  // 0.47 m across, not flat
  EXPECT_NE(GeometryProblem("bed", cushion, {}, floors).find("at least"), std::string::npos);
  EXPECT_EQ(GeometryProblem("chair", cushion, {}, floors), "");
}

// The points around a box in front of a wall are the wall's.
TEST(GeometryProblem, SurfaceAroundSeesWhatIsBesideTheBox) {
  Mesh m = testing::BoxMesh({-0.5, -0.5, 2.0}, {0.5, 0.5, 2.6});
  m.Append(testing::BoxMesh({-4, -4, 6}, {4, 4, 6.2}));
  const RaycastScene scene(m);
  Detection box;  // the object's image: 200-px frame, 90°, so ±0.5 m at 2 m is x 50…150
  box.bbox_x = 50;
  box.bbox_y = 50;
  box.bbox_w = 100;
  box.bbox_h = 100;
  const auto around = SurfaceAround(scene, Pose{}, FrameSpec{0, 0, 90, 200}, box);
  ASSERT_EQ(around.size(), 4u * 48);  // all inside the frame, all on the wall
  for (const Eigen::Vector3d& p : around) EXPECT_NEAR(p.z(), 6.0, 1e-4);
}

}  // namespace
}  // namespace sg3d
