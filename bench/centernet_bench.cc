// The real detector's cost: one 800×800 frame (resized to the graph's 512×512 input), and the
// model load. A paper225 panorama costs 225 frames.
#include <benchmark/benchmark.h>

#include "detect/centernet.h"
#include "framing/image_io.h"

namespace sg3d {
namespace {

void BM_CenterNetFrame800(benchmark::State& state) {
  const CenterNet net(DefaultCenterNetDir());
  Image8 photo;
  ReadColorImage("/usr/share/darknet/data/dog.jpg", &photo);
  Image8 frame;  // an 800 × 800 frame-sized input: nearest resize of the photo
  frame.Resize(800, 800, 3);
  for (int y = 0; y < 800; ++y) {
    for (int x = 0; x < 800; ++x) {
      for (int c = 0; c < 3; ++c) {
        frame.at(x, y, c) = photo.at(x * photo.width / 800, y * photo.height / 800, c);
      }
    }
  }
  for (auto _ : state) {
    auto d = net.Detect(frame, 0.3);
    benchmark::DoNotOptimize(d.data());
  }
}
BENCHMARK(BM_CenterNetFrame800)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CenterNetLoad(benchmark::State& state) {
  for (auto _ : state) {
    CenterNet net(DefaultCenterNetDir());
    benchmark::DoNotOptimize(&net);
  }
}
BENCHMARK(BM_CenterNetLoad)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
