// Framing hot paths (docs/CONVENTIONS.md): sampling the 225 frames of a 2048×1024 panorama (≤ 0.4 s on 2
// threads) and aggregating one panorama's detections (≤ 0.5 s), detector excluded.
#include <benchmark/benchmark.h>
#include <tbb/parallel_for.h>

#include <cmath>

#include "aggregate/aggregate.h"
#include "framing/frame_sampler.h"

namespace sg3d {
namespace {

constexpr int kW = 2048, kH = 1024;

Image8 Panorama() {
  Image8 img;
  img.Resize(kW, kH, 3);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      for (int c = 0; c < 3; ++c) img.at(x, y, c) = static_cast<uint8_t>((x * (c + 1) + y) & 255);
    }
  }
  return img;
}

void BM_Sample225Frames(benchmark::State& state) {
  const auto specs = MakeFrameSet("paper225");
  const Image8 pano = Panorama();
  FrameSampler sampler(kW, kH);
  sampler.Prepare(specs);  // once per panorama size, not per panorama
  for (auto _ : state) {
    sampler.SetPanorama(pano);
    tbb::parallel_for(size_t{0}, specs.size(), [&](size_t i) {
      thread_local Image8 frame;
      sampler.SampleColor(specs[i], &frame);
      benchmark::DoNotOptimize(frame.data.data());
    });
  }
}
BENCHMARK(BM_Sample225Frames)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PrepareMaps(benchmark::State& state) {
  const auto specs = MakeFrameSet("paper225");
  for (auto _ : state) {
    FrameSampler sampler(kW, kH);
    sampler.Prepare(specs);
  }
}
BENCHMARK(BM_PrepareMaps)->Unit(benchmark::kMillisecond)->UseRealTime();

// 225 frames, each with detections of 8 objects spread around the panorama, as masks.
std::vector<FrameDetections> Detections() {
  LabelImage world;
  world.Resize(kW, kH, 1);
  const EquirectangularModel m(kW, kH);
  for (int y = 0; y < kH; ++y) {
    for (int x = 0; x < kW; ++x) {
      const Eigen::Vector3d d = m.PixelToRay(x + 0.5, y + 0.5);
      uint32_t label = 0;
      for (int k = 0; k < 8; ++k) {
        const double lon = -M_PI + k * M_PI / 4 + 0.2, lat = (k % 3 - 1) * 0.2;
        const Eigen::Vector3d c(std::cos(lat) * std::sin(lon), -std::sin(lat),
                                std::cos(lat) * std::cos(lon));
        if (c.dot(d) > std::cos(0.18)) label = k + 1;
      }
      world.at(x, y) = label;
    }
  }
  const auto specs = MakeFrameSet("paper225");
  FrameSampler sampler(kW, kH);
  sampler.Prepare(specs);
  sampler.SetLabels(world);
  static const char* kClasses[] = {"chair", "couch", "tv", "bed", "sink", "oven", "clock", "vase"};
  std::vector<FrameDetections> out;
  for (const FrameSpec& spec : specs) {
    LabelImage f;
    sampler.SampleLabels(spec, &f);
    FrameDetections fd{spec, {}};
    for (uint32_t l = 1; l <= 8; ++l) {
      std::vector<uint8_t> mask(f.data.size());
      int x0 = spec.size, y0 = spec.size, x1 = -1, y1 = -1;
      for (int y = 0; y < spec.size; ++y) {
        for (int x = 0; x < spec.size; ++x) {
          if (f.at(x, y) != l) continue;
          mask[static_cast<size_t>(y) * spec.size + x] = 1;
          x0 = std::min(x0, x), y0 = std::min(y0, y), x1 = std::max(x1, x), y1 = std::max(y1, y);
        }
      }
      if (x1 < 0) continue;
      Detection d;
      d.cls = kClasses[l - 1];
      d.score = 0.9;
      d.bbox_x = x0, d.bbox_y = y0, d.bbox_w = x1 - x0 + 1, d.bbox_h = y1 - y0 + 1;
      d.mask = EncodeMask(mask.data(), spec.size, spec.size);
      fd.detections.push_back(d);
    }
    out.push_back(fd);
  }
  return out;
}

void BM_AggregatePanorama(benchmark::State& state) {
  const auto frames = Detections();
  size_t n = 0;
  for (const auto& f : frames) n += f.detections.size();
  for (auto _ : state) {
    auto r = AggregatePanorama(kW, kH, frames, {});
    benchmark::DoNotOptimize(r.instances.data());
  }
  state.counters["detections"] = static_cast<double>(n);
}
BENCHMARK(BM_AggregatePanorama)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
