#include "aggregate/aggregate.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "framing/frame_sampler.h"

namespace sg3d {
namespace {

constexpr int kW = 512, kH = 256;

// A label panorama with round objects: (longitude°, latitude°, angular radius°) → label i + 1.
LabelImage World(const std::vector<Eigen::Vector3d>& discs) {
  LabelImage img;
  img.Resize(kW, kH, 1);
  const EquirectangularModel m(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const Eigen::Vector3d d = m.PixelToRay(x + 0.5, y + 0.5);
      img.at(x, y) = 0;
      for (size_t i = 0; i < discs.size(); ++i) {
        const double lon = discs[i].x() * M_PI / 180, lat = discs[i].y() * M_PI / 180;
        const Eigen::Vector3d c(std::cos(lat) * std::sin(lon), -std::sin(lat),
                                std::cos(lat) * std::cos(lon));
        if (std::acos(std::clamp(c.dot(d), -1.0, 1.0)) < discs[i].z() * M_PI / 180) {
          img.at(x, y) = static_cast<uint32_t>(i + 1);
        }
      }
    }
  }
  return img;
}

// What a perfect detector reports in each frame: every visible label, with the given class.
std::vector<FrameDetections> PerfectDetections(const LabelImage& world,
                                               const std::vector<FrameSpec>& specs,
                                               const std::vector<std::string>& classes,
                                               double score = 0.9) {
  FrameSampler sampler(kW, kH);
  sampler.Prepare(specs);
  sampler.SetLabels(world);
  std::vector<FrameDetections> out;
  for (const FrameSpec& spec : specs) {
    LabelImage f;
    sampler.SampleLabels(spec, &f);
    FrameDetections fd{spec, {}};
    for (uint32_t label = 1; label <= classes.size(); ++label) {
      std::vector<uint8_t> mask(f.data.size());
      int x0 = spec.size, y0 = spec.size, x1 = -1, y1 = -1;
      for (int y = 0; y < spec.size; ++y) {
        for (int x = 0; x < spec.size; ++x) {
          if (f.at(x, y) != label) continue;
          mask[y * spec.size + x] = 1;
          x0 = std::min(x0, x);
          y0 = std::min(y0, y);
          x1 = std::max(x1, x);
          y1 = std::max(y1, y);
        }
      }
      if (x1 < 0) continue;
      Detection d;
      d.cls = classes[label - 1];
      d.score = score;
      d.bbox_x = x0;
      d.bbox_y = y0;
      d.bbox_w = x1 - x0 + 1;
      d.bbox_h = y1 - y0 + 1;
      d.mask = EncodeMask(mask.data(), spec.size, spec.size);
      fd.detections.push_back(d);
    }
    out.push_back(fd);
  }
  return out;
}

double IoU(const Rle& a, const LabelImage& world, uint32_t label) {
  const auto m = DecodeMask(a);
  size_t inter = 0, uni = 0;
  for (size_t i = 0; i < m.size(); ++i) {
    const bool t = world.data[i] == label;
    inter += (m[i] && t);
    uni += (m[i] || t);
  }
  return uni ? static_cast<double>(inter) / uni : 0.0;
}

std::vector<FrameSpec> Ring(double pitch, double fov, int size = 200) {
  std::vector<FrameSpec> specs;
  for (int k = 0; k < 24; ++k) specs.push_back({-180.0 + 15.0 * k, pitch, fov, size});
  return specs;
}

TEST(Aggregate, ObjectSeenInManyFramesBecomesOneInstance) {
  const LabelImage world = World({{30, 5, 12}});
  const auto frames = PerfectDetections(world, Ring(0, 90), {"chair"});
  size_t seen = 0;
  for (const auto& f : frames) seen += f.detections.size();
  ASSERT_GE(seen, 6u);
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_EQ(r.instances[0].cls, "chair");
  EXPECT_GT(IoU(r.instances[0].mask, world, 1), 0.95);
  EXPECT_EQ(r.instances[0].frames, static_cast<int>(seen));
  for (const auto& f : r.outcomes) {
    for (const auto& o : f) EXPECT_EQ(o.instance, 0);
  }
}

TEST(Aggregate, MislabelledDetectionInOneFrameIsRelabelled) {
  const LabelImage world = World({{0, 0, 10}});
  auto frames = PerfectDetections(world, Ring(0, 75), {"chair"});
  size_t changed_frame = 0;
  for (size_t f = 0; f < frames.size(); ++f) {
    if (!frames[f].detections.empty() && frames[f].spec.yaw_deg == 15) {
      frames[f].detections[0].cls = "couch";
      changed_frame = f;
    }
  }
  ASSERT_GT(changed_frame, 0u);
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  EXPECT_EQ(r.outcomes[changed_frame][0].final_cls, "chair");
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_EQ(r.instances[0].cls, "chair");
}

TEST(Aggregate, CentredDetectionOutvotesTruncatedOne) {
  // One frame centred on the object says chair; one that cuts the object at its border says
  // couch with a higher score. Distance weighting trusts the centred one; score weighting the
  // truncated one (the official code's choice).
  const LabelImage world = World({{0, 0, 8}});
  auto centred = PerfectDetections(world, {{0, 0, 90, 200}}, {"chair"}, 0.8);
  auto edge = PerfectDetections(world, {{50, 0, 90, 200}}, {"couch"}, 0.95);
  ASSERT_EQ(edge[0].detections.size(), 1u);
  ASSERT_LT(edge[0].detections[0].bbox_x, 1.0);  // cut by the left border
  std::vector<FrameDetections> frames = {centred[0], edge[0]};
  const PanoramaAggregation by_distance = AggregatePanorama(kW, kH, frames, {});
  ASSERT_EQ(by_distance.instances.size(), 1u);
  EXPECT_EQ(by_distance.instances[0].cls, "chair");
  EXPECT_EQ(by_distance.outcomes[1][0].final_cls, "chair");
  EXPECT_NEAR(
      by_distance.outcomes[1][0].weight,
      0.95 / std::hypot(edge[0].detections[0].bbox_x + edge[0].detections[0].bbox_w / 2 - 100,
                        edge[0].detections[0].bbox_y + edge[0].detections[0].bbox_h / 2 - 100),
      1e-9);
  AggregationOptions score_only;
  score_only.weighting = "score";
  const PanoramaAggregation by_score = AggregatePanorama(kW, kH, frames, score_only);
  EXPECT_EQ(by_score.outcomes[1][0].final_cls, "couch");  // keeps its label and its pixels
  bool couch = false;
  for (const auto& i : by_score.instances) couch |= i.cls == "couch";
  EXPECT_TRUE(couch);
}

TEST(Aggregate, ObjectOnTheSeamStaysOneInstance) {
  const LabelImage world = World({{180, -5, 10}, {-60, 0, 6}});
  const auto frames = PerfectDetections(world, Ring(0, 90), {"couch", "tv"});
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  ASSERT_EQ(r.instances.size(), 2u);
  std::map<std::string, const PanoInstanceResult*> by_class;
  for (const auto& i : r.instances) by_class[i.cls] = &i;
  ASSERT_TRUE(by_class.count("couch"));
  const auto mask = DecodeMask(by_class["couch"]->mask);
  bool left = false, right = false;
  for (int y = 0; y < kH; ++y) {
    left |= mask[y * kW] != 0;
    right |= mask[y * kW + kW - 1] != 0;
  }
  EXPECT_TRUE(left && right);  // it covers both edges, as one instance
  EXPECT_GT(IoU(by_class["couch"]->mask, world, 1), 0.95);
}

TEST(Aggregate, TwoSeparateObjectsOfOneClassAreTwoInstances) {
  const LabelImage world = World({{-40, 0, 6}, {40, 0, 6}});
  const auto frames = PerfectDetections(world, Ring(0, 90), {"chair", "chair"});
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  EXPECT_EQ(r.instances.size(), 2u);
  // Scores rank well-supported instances high: many frames, high detection scores.
  for (const auto& i : r.instances) {
    EXPECT_GT(i.score, 0.8);
    EXPECT_LE(i.score, 0.9);
  }
}

TEST(Aggregate, BoxOnlyDetectionsPaintTheirBox) {
  const LabelImage world = World({{0, 0, 10}});
  auto frames = PerfectDetections(world, {{0, 0, 90, 200}}, {"tv"});
  frames[0].detections[0].mask.reset();
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  ASSERT_EQ(r.instances.size(), 1u);
  // The box holds the disc: the instance covers it and more.
  const auto mask = DecodeMask(r.instances[0].mask);
  size_t covered = 0, disc = 0;
  for (size_t i = 0; i < mask.size(); ++i) {
    if (world.data[i] == 1) {
      ++disc;
      covered += mask[i];
    }
  }
  EXPECT_EQ(covered, disc);
  EXPECT_GT(r.instances[0].mask.Area(), disc);
}

TEST(Aggregate, PoleFramesAggregate) {
  // Straight up: the frame holds the pole, so its detection spans every longitude.
  const LabelImage world = World({{0, 85, 12}});
  const auto frames = PerfectDetections(world, {{0, 90, 90, 200}}, {"clock"});
  ASSERT_EQ(frames[0].detections.size(), 1u);
  const PanoramaAggregation r = AggregatePanorama(kW, kH, frames, {});
  ASSERT_EQ(r.instances.size(), 1u);
  EXPECT_GT(IoU(r.instances[0].mask, world, 1), 0.9);
}

// A pinhole image's tiles: each detection's mask lands where its tile sits in the image, two
// overlapping tiles' detections of one thing make one instance, and an instance touching the
// left and right edges is two things (a pinhole image has no seam).
TEST(Aggregate, TilesOfAPinholeImageLandInPlaceAndDoNotWrap) {
  const int w = 96, h = 40;
  const PinholeModel cam(w, h, 50, 50, 48, 20);
  const std::vector<FrameSpec> tiles = ImageTiles(cam, "tiles:64");  // x0 = 0 and 32
  ASSERT_EQ(tiles.size(), 2u);
  auto block = [&](const FrameSpec& t, int x0, int x1, const std::string& cls) {
    std::vector<uint8_t> m(static_cast<size_t>(t.Width()) * t.Height(), 0);
    for (int y = 10; y < 30; ++y) {
      for (int x = x0 - t.tile->x0; x < x1 - t.tile->x0; ++x) {
        if (x >= 0 && x < t.Width()) m[static_cast<size_t>(y) * t.Width() + x] = 1;
      }
    }
    Detection d;
    d.cls = cls;
    d.score = 0.9;
    d.mask = EncodeMask(m.data(), t.Height(), t.Width());
    int bx, by, bw, bh;
    d.mask->BoundingBox(&bx, &by, &bw, &bh);
    d.bbox_x = bx, d.bbox_y = by, d.bbox_w = bw, d.bbox_h = bh;
    return d;
  };
  std::vector<FrameDetections> frames(2);
  frames[0].spec = tiles[0];
  frames[1].spec = tiles[1];
  // A couch over image columns 40..56, seen by both tiles; chairs at both edges of the image.
  frames[0].detections = {block(tiles[0], 40, 56, "couch"), block(tiles[0], 0, 6, "chair")};
  frames[1].detections = {block(tiles[1], 40, 56, "couch"), block(tiles[1], 90, 96, "chair")};
  const PanoramaAggregation r = AggregatePanorama(w, h, frames, {}, /*wraps=*/false);
  std::map<std::string, int> count;
  for (const PanoInstanceResult& i : r.instances) {
    ++count[i.cls];
    int bx, by, bw, bh;
    i.mask.BoundingBox(&bx, &by, &bw, &bh);
    EXPECT_EQ(by, 10);
    EXPECT_EQ(bh, 20);
    if (i.cls == "couch") {
      EXPECT_EQ(bx, 40);  // image columns, not tile columns
      EXPECT_EQ(bw, 16);
      EXPECT_EQ(i.frames, 2);
    }
  }
  EXPECT_EQ(count["couch"], 1);
  EXPECT_EQ(count["chair"], 2);
  // The same detections on a panorama of that size would join the chairs across the seam.
  const PanoramaAggregation wrapped = AggregatePanorama(w, h, frames, {}, /*wraps=*/true);
  size_t chairs = 0;
  for (const PanoInstanceResult& i : wrapped.instances) chairs += i.cls == "chair";
  EXPECT_EQ(chairs, 1u);
}

}  // namespace
}  // namespace sg3d
