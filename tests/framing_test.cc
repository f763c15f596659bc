#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <set>

#include "framing/frame_sampler.h"
#include "framing/frame_set.h"
#include "framing/frame_stage.h"
#include "framing/image_choice.h"
#include "util/error.h"

namespace sg3d {
namespace {

TEST(FrameSet, PaperAndCubeSets) {
  const auto paper = MakeFrameSet("paper225");
  ASSERT_EQ(paper.size(), 225u);
  std::set<std::string> names;
  for (const auto& f : paper) names.insert(f.Suffix());
  EXPECT_EQ(names.size(), 225u);
  EXPECT_TRUE(names.count("y-180_p-15_f75"));
  EXPECT_TRUE(names.count("y180_p15_f105"));  // both ends of the yaw range, as in the official code
  const auto ring = MakeFrameSet("ring24");   // yaw every 30° at pitch 0, two FoVs, no repeat
  ASSERT_EQ(ring.size(), 24u);
  names.clear();
  for (const auto& f : ring) {
    EXPECT_EQ(f.pitch_deg, 0);
    names.insert(f.Suffix());
  }
  EXPECT_EQ(names.size(), 24u);
  EXPECT_TRUE(names.count("y-180_p0_f75") && names.count("y150_p0_f105"));
  const auto cube = MakeFrameSet("cube6");
  ASSERT_EQ(cube.size(), 6u);
  EXPECT_EQ(cube[4].pitch_deg, 90);
  const auto custom = MakeFrameSet("10:5:60,20:0:90:400");
  ASSERT_EQ(custom.size(), 2u);
  EXPECT_EQ(custom[1].size, 400);
  EXPECT_THROW(MakeFrameSet("paper226"), Error);
  // Angles that are not finite are refused naming them, not passed to the ray caster.
  for (const std::string bad : {"nan:0:90", "inf:0:90", "-inf:0:90", "0:nan:90", "0:inf:90",
                                "0:0:nan", "0:0:inf", "400:0:90"}) {
    EXPECT_THROW(MakeFrameSet(bad), Error) << bad;
  }
  EXPECT_THROW(MakeFrameSet("10:5"), Error);
  EXPECT_THROW(MakeFrameSet("10:5:200"), Error);
  EXPECT_THROW(MakeFrameSet("10:5:60,10:5:60"), Error);
}

TEST(FrameSet, YawAndPitchLookWhereTheyShould) {
  const FrameSpec f{90, 0, 90, 800};
  const Eigen::Vector3d ahead = f.PanoFromFrame() * Eigen::Vector3d(0, 0, 1);
  EXPECT_NEAR((ahead - Eigen::Vector3d(1, 0, 0)).norm(), 0, 1e-12);  // longitude 90°: +x
  const FrameSpec up{0, 30, 90, 800};
  const Eigen::Vector3d a = up.PanoFromFrame() * Eigen::Vector3d(0, 0, 1);
  EXPECT_NEAR(a.y(), -std::sin(M_PI / 6), 1e-12);  // pitch > 0 looks up (−y)
  // The frame's centre sits on the panorama pixel of longitude ψ, latitude θ.
  const FrameSpec g{-45, 15, 75, 800};
  const Eigen::Vector2d p = FramePixelToPanorama(g, 2048, 1024, 400, 400);
  EXPECT_NEAR(p.x(), (-45.0 + 180.0) / 360.0 * 2048, 1e-9);
  EXPECT_NEAR(p.y(), (90.0 - 15.0) / 180.0 * 1024, 1e-9);
}

// A panorama whose every pixel has its own label: the sampled frame must show, at each pixel,
// exactly the panorama pixel that the frame's geometry says.
// The stride --max-images raises to: the smallest k with ceil(n / k) <= the bound.
TEST(FrameOptions, MaxImagesRaisesTheStrideJustEnough) {
  FrameOptions o;  // stride 1, at most 600
  EXPECT_EQ(EffectiveImageStride(o, 600), 1);
  EXPECT_EQ(EffectiveImageStride(o, 601), 2);   // ceil(601 / 2) = 301
  EXPECT_EQ(EffectiveImageStride(o, 5000), 9);  // ceil(5000 / 9) = 556; every 8th would be 625
  EXPECT_EQ(EffectiveImageStride(o, 0), 1);
  o.image_stride = 10;
  EXPECT_EQ(EffectiveImageStride(o, 5000), 10);  // already within: 500
  o.image_stride = 1;
  o.max_images = 0;
  EXPECT_EQ(EffectiveImageStride(o, 5000), 1);  // no bound
  // Options recorded before the bound existed read back without one.
  EXPECT_EQ(FrameOptions::FromJson(R"({"frame_set": "paper225", "image_stride": 2})").max_images,
            0);
  EXPECT_EQ(FrameOptions::FromJson(FrameOptions().ToJson()).max_images, 600);
}

TEST(FrameSampler, EachFramePixelSeesItsPanoramaPixel) {
  const int w = 256, h = 128;
  LabelImage pano;
  pano.Resize(w, h, 1);
  for (int i = 0; i < w * h; ++i) pano.data[i] = static_cast<uint32_t>(i + 1);
  const std::vector<FrameSpec> specs = {
      {0, 0, 90, 64}, {90, 15, 75, 64}, {-180, -15, 105, 64}, {172.5, 0, 60, 48}, {0, 90, 90, 64}};
  FrameSampler sampler(w, h);
  sampler.Prepare(specs);
  sampler.SetLabels(pano);
  size_t checked = 0;
  for (const FrameSpec& spec : specs) {
    LabelImage frame;
    sampler.SampleLabels(spec, &frame);
    for (int y = 0; y < spec.size; ++y) {
      for (int x = 0; x < spec.size; ++x) {
        const Eigen::Vector2d p = FramePixelToPanorama(spec, w, h, x + 0.5, y + 0.5);
        const double fx = p.x() - std::floor(p.x()), fy = p.y() - std::floor(p.y());
        if (fx < 1e-3 || fx > 1 - 1e-3 || fy < 1e-3 || fy > 1 - 1e-3) continue;  // on an edge
        const int u = static_cast<int>(std::floor(p.x())) % w;
        const int v = std::min(h - 1, static_cast<int>(std::floor(p.y())));
        ASSERT_EQ(frame.at(x, y), static_cast<uint32_t>(v * w + u + 1))
            << spec.Suffix() << " at " << x << "," << y;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 15000u);
}

TEST(FrameSampler, ColourIsBilinearAndWrapsAtTheSeam) {
  const int w = 64, h = 32;
  Image8 pano;
  pano.Resize(w, h, 3);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      pano.at(x, y, 0) = static_cast<uint8_t>(x * 4);  // a ramp in x, broken at the seam
      pano.at(x, y, 1) = 100;
      pano.at(x, y, 2) = static_cast<uint8_t>(y * 8);
    }
  }
  const FrameSpec back{180, 0, 40, 20};  // looks at the seam
  FrameSampler sampler(w, h);
  sampler.Prepare({back});
  sampler.SetPanorama(pano);
  Image8 frame;
  sampler.SampleColor(back, &frame);
  EXPECT_EQ(frame.at(10, 10, 1), 100);
  // Left of the centre: high x of the panorama; right of it: low x.
  EXPECT_GT(frame.at(2, 10, 0), 200);
  EXPECT_LT(frame.at(17, 10, 0), 40);
}

// A pinhole camera's frames are tiles of its own image: as few as cover it, evenly overlapped,
// the first at 0 and the last flush with the edge, each with the camera's lens moved.
TEST(ImageTiles, CoverTheImageEvenly) {
  const PinholeModel cam(640, 480, 500, 500, 320, 240, Distortion{-0.2, 0, 0, 0, 0});
  const std::vector<FrameSpec> whole = ImageTiles(cam, "whole");
  ASSERT_EQ(whole.size(), 1u);
  EXPECT_EQ(whole[0].Width(), 640);
  EXPECT_EQ(whole[0].Height(), 480);
  EXPECT_EQ(whole[0].Suffix(), "x0_y0_w640_h480");
  EXPECT_TRUE(whole[0].PanoFromFrame().isIdentity());
  const std::vector<FrameSpec> tiles = ImageTiles(cam, "tiles:256");
  ASSERT_EQ(tiles.size(), 6u);  // ⌈640/256⌉ = 3 across, ⌈480/256⌉ = 2 down
  std::set<int> xs, ys;
  for (const FrameSpec& t : tiles) {
    ASSERT_TRUE(t.tile);
    EXPECT_EQ(t.Width(), 256);
    EXPECT_EQ(t.Height(), 256);
    xs.insert(t.tile->x0);
    ys.insert(t.tile->y0);
    // Tile pixel → image pixel, and the same ray through the tile's lens as the camera's.
    const Eigen::Vector2d p = FramePixelToPanorama(t, 640, 480, 7.5, 9.5);
    EXPECT_DOUBLE_EQ(p.x(), t.tile->x0 + 7.5);
    EXPECT_DOUBLE_EQ(p.y(), t.tile->y0 + 9.5);
    EXPECT_NEAR((t.Model().PixelToRay(7.5, 9.5) - cam.PixelToRay(p.x(), p.y())).norm(), 0, 1e-12);
  }
  EXPECT_EQ(xs, (std::set<int>{0, 192, 384}));
  EXPECT_EQ(ys, (std::set<int>{0, 224}));
  // A tile wider than the image is the image's width.
  EXPECT_EQ(ImageTiles(cam, "tiles:1024").size(), 1u);
  EXPECT_EQ(ImageTiles(cam, "tiles:1024")[0].Width(), 640);
  EXPECT_THROW(ImageTiles(cam, "tiles:8"), Error);
  EXPECT_THROW(ImageTiles(cam, "tiles:25x"), Error);
  EXPECT_THROW(ImageTiles(cam, "halves"), Error);
}

TEST(FrameSampler, ATileIsACropOfTheImage) {
  const PinholeModel cam(40, 30, 30, 30, 20, 15);
  Image8 image;
  image.Resize(40, 30, 3);
  for (size_t i = 0; i < image.data.size(); ++i) image.data[i] = static_cast<uint8_t>(i * 7);
  FrameSampler sampler(40, 30);
  const std::vector<FrameSpec> tiles = ImageTiles(cam, "tiles:32");
  ASSERT_EQ(tiles.size(), 2u);  // 40 wide: two 32-wide tiles at 0 and 8; 30 high: one
  sampler.Prepare(tiles);
  sampler.SetPanorama(image);
  Image8 out;
  sampler.SampleColor(tiles[1], &out);
  ASSERT_EQ(out.width, 32);
  ASSERT_EQ(out.height, 30);
  for (int y = 0; y < 30; ++y) {
    for (int x = 0; x < 32; ++x) {
      for (int c = 0; c < 3; ++c) {
        ASSERT_EQ(out.data[(static_cast<size_t>(y) * 32 + x) * 3 + c],
                  image.data[(static_cast<size_t>(y) * 40 + x + 8) * 3 + c]);
      }
    }
  }
}

// A wall at x = 5 (y −20..20, z 0..3) and 64 × 48 images at (0, 0, 1.5) that see it head-on.
struct OneWall {
  Mesh mesh;
  std::unique_ptr<RaycastScene> scene;
  OneWall() {
    mesh.vertices = {5, -20, 0, 5, 20, 0, 5, 20, 3, 5, -20, 3};
    mesh.faces = {0, 1, 2, 0, 2, 3};
    scene = std::make_unique<RaycastScene>(mesh);
  }
};

PosedImage Image(const Eigen::Vector3d& at, double yaw_rad, double fx = 40) {
  return {LevelPose(at, yaw_rad), PinholeModel(64, 48, fx, fx, 32, 24)};
}

TEST(ImageChoice, AnImageIsChosenForTheSurfaceItAddsWellSeen) {
  const OneWall w;
  const PosedImage front = Image({0, 0, 1.5}, 0);
  CoverageChoice one;
  one.views = 1;
  // The same view again adds nothing; looking away sees no surface.
  EXPECT_EQ(ChooseByCoverage(w.mesh, {false, false}, *w.scene,
                             {front, front, Image({0, 0, 1.5}, M_PI)}, one),
            (std::vector<bool>{true, false, false}));
  CoverageChoice two;
  two.views = 2;  // a surface needs two images: the second is chosen, the third is not
  EXPECT_EQ(ChooseByCoverage(w.mesh, {false, false}, *w.scene, {front, front, front}, two),
            (std::vector<bool>{true, true, false}));
  // Along the wall from 0.1 m off it, every ray meets it over 78° from its normal (a 23° wide
  // view): grazing covers nothing, so it is not chosen even first.
  const PosedImage along = Image({4.9, -15, 1.5}, M_PI / 2, 160);
  EXPECT_EQ(ChooseByCoverage(w.mesh, {false, false}, *w.scene, {along, front}, one),
            (std::vector<bool>{false, true}));
  // A wall, floor or ceiling (structure) covers nothing: objects are what the images are for.
  EXPECT_EQ(ChooseByCoverage(w.mesh, {true, true}, *w.scene, {front}, one),
            (std::vector<bool>{false}));
  // The view sees 8 m of the wall (5 m × 32 / 40 either side); 4 m along it half is new:
  // chosen at a share of 0.4, not at 0.6.
  const PosedImage right = Image({0, 4, 1.5}, 0);
  one.min_new_share = 0.4;
  EXPECT_EQ(ChooseByCoverage(w.mesh, {false, false}, *w.scene, {front, right}, one),
            (std::vector<bool>{true, true}));
  one.min_new_share = 0.6;
  EXPECT_EQ(ChooseByCoverage(w.mesh, {false, false}, *w.scene, {front, right}, one),
            (std::vector<bool>{true, false}));
}

TEST(ImageChoice, OptionsAreCheckedAndRoundTrip) {
  FrameOptions o;
  o.image_stride = 5;
  o.image_coverage = 0.25;
  o.image_coverage_views = 4;
  const FrameOptions back = FrameOptions::FromJson(o.ToJson());
  EXPECT_EQ(back.image_coverage, 0.25);
  EXPECT_EQ(back.image_coverage_views, 4);
  EXPECT_EQ(ImageChoiceText(back), "every 5th, by coverage (0.25 new, 4 views)");
  EXPECT_EQ(FrameOptions::FromJson(R"({"image_stride": 1})").image_coverage, 0.0);  // older rows
  o.image_stride = 12;
  o.image_coverage = 0;
  EXPECT_EQ(ImageChoiceText(o), "every 12th");
  o.image_coverage = 1.5;
  EXPECT_THROW(o.Check(), Error);
  o.image_coverage = 0.5;
  o.image_coverage_views = 0;
  EXPECT_THROW(o.Check(), Error);
}

}  // namespace
}  // namespace sg3d
