// The real detector's cost and this CPU's floor for it (docs/BENCHMARKS.md, issue 18):
//   - BM_FmaPeak: fused multiply-adds from registers only (AVX-512 where the CPU has it, else
//     AVX2), per thread: the arithmetic ceiling.
//   - BM_Sgemm: OpenBLAS single-precision GEMM, square and shaped like the network's biggest
//     1 × 1 convolutions: what a tuned kernel reaches with memory traffic.
//   - BM_XnnpackForward: the network alone on XNNPACK, one core, against that floor, also with
//     several frames per pass (a batch).
//   - BM_CenterNetFrame800: one 800×800 frame (resized to the graph's 512×512 input), forward
//     pass and decoding; BM_CenterNetTwoCallers: two frames at a time, as the detect stage
//     runs them; BM_CenterNetOpenCvThreads/T: OpenCV's thread count; BM_CenterNetLoad.
// `centernet_bench --cost` prints the network's multiply-adds and last-pass milliseconds by
// layer type instead of benchmarking.
#include <benchmark/benchmark.h>
#include <cblas.h>
#include <immintrin.h>

#include <cstdio>
#include <cstring>
#include <memory>
#include <opencv2/core.hpp>
#include <thread>
#include <vector>

#include "detect/centernet.h"
#include "detect/centernet_xnnpack.h"
#include "detect/tfjs_graph.h"
#include "framing/image_io.h"

namespace sg3d {
namespace {

// 16 independent accumulator chains hide the FMA latency (4 cycles, 2 ports: 8 in flight).
// One function per instruction set, each compiled for it whole, so the intrinsics inline.
#define SG3D_FMA_LOOP(V, FMA, SET)                              \
  V acc[16];                                                    \
  for (int i = 0; i < 16; ++i) acc[i] = SET(1.0f + 1e-7f * i);  \
  const V a = SET(0.999999f), b = SET(1e-7f);                   \
  for (int64_t n = 0; n < iterations; ++n) {                    \
    for (int i = 0; i < 16; ++i) acc[i] = FMA(acc[i], a, b);    \
  }                                                             \
  for (int i = 1; i < 16; ++i) acc[0] = FMA(acc[0], a, acc[i]); \
  float out[sizeof(V) / sizeof(float)];                         \
  std::memcpy(out, &acc[0], sizeof(V));                         \
  return out[0];

__attribute__((target("avx512f"))) double Fma512Loop(int64_t iterations) {
  SG3D_FMA_LOOP(__m512, _mm512_fmadd_ps, _mm512_set1_ps)
}
__attribute__((target("avx2,fma"))) double Fma256Loop(int64_t iterations) {
  SG3D_FMA_LOOP(__m256, _mm256_fmadd_ps, _mm256_set1_ps)
}
#undef SG3D_FMA_LOOP

void BM_FmaPeak(benchmark::State& state) {
  const bool avx512 = __builtin_cpu_supports("avx512f");
  if (!avx512 && !(__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))) {
    state.SkipWithError("neither AVX-512 nor AVX2 with FMA on this CPU");
    return;
  }
  const int threads = static_cast<int>(state.range(0));
  const int64_t n = 20'000'000;
  const double lanes = avx512 ? 16 : 8;
  for (auto _ : state) {
    std::vector<std::thread> pool;
    std::vector<double> sink(threads);
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] { sink[t] = avx512 ? Fma512Loop(n) : Fma256Loop(n); });
    }
    for (auto& th : pool) th.join();
    benchmark::DoNotOptimize(sink.data());
  }
  // Two flops per lane per FMA, 16 chains per iteration.
  state.counters["GFLOPs"] = benchmark::Counter(
      2.0 * lanes * 16 * n * threads * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.SetLabel(avx512 ? "avx512" : "avx2");
}
BENCHMARK(BM_FmaPeak)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// M × K times K × N. Args: M, N, K, threads.
void BM_Sgemm(benchmark::State& state) {
  const int m = static_cast<int>(state.range(0)), n = static_cast<int>(state.range(1)),
            k = static_cast<int>(state.range(2));
  openblas_set_num_threads(static_cast<int>(state.range(3)));
  std::vector<float> a(static_cast<size_t>(m) * k, 0.5f), b(static_cast<size_t>(k) * n, 0.25f),
      c(static_cast<size_t>(m) * n);
  for (auto _ : state) {
    cblas_sgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, m, n, k, 1.0f, a.data(), k, b.data(), n,
                0.0f, c.data(), n);
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["GFLOPs"] =
      benchmark::Counter(2.0 * m * n * k * state.iterations() / 1e9, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_Sgemm)
    ->Args({1024, 1024, 1024, 1})
    ->Args({1024, 1024, 1024, 2})
    // The network's 1 × 1 convolutions as GEMMs, one core: at stride 8 (64 × 64 pixels,
    // 40 → 120 channels), at stride 32 (16 × 16 pixels, 160 → 960), in the head (128 × 128
    // pixels, 64 → 64).
    ->Args({120, 64 * 64, 40, 1})
    ->Args({960, 16 * 16, 160, 1})
    ->Args({64, 128 * 128, 64, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The XNNPACK forward pass alone (no resize, no decoding), one core: what is compared with the
// floor above.
// Args: input side, frames per pass (a batch); time per frame.
void BM_XnnpackForward(benchmark::State& state) {
  const std::string dir = DefaultCenterNetDir();
  const tfjs::Graph graph(dir + "/centernet.json", dir + "/centernet.bin");
  const int side = static_cast<int>(state.range(0)), batch = static_cast<int>(state.range(1));
  XnnNetwork net(graph, "tower_0/keypoints", "tower_0/wh", side, batch);
  std::vector<float> input(static_cast<size_t>(batch) * side * side * 3 + XnnNetwork::kInputPadding,
                           128.0f);
  for (auto _ : state) net.Run(input.data());
  state.counters["ms_per_frame"] = benchmark::Counter(
      1e3 * state.iterations() * batch, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel("input " + std::to_string(side) + ", batch " + std::to_string(batch));
}
BENCHMARK(BM_XnnpackForward)
    ->Args({512, 1})
    ->Args({512, 2})
    ->Args({512, 4})
    ->Args({384, 1})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

Image8 Frame800() {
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
  return frame;
}

double MultiplyAdds(const CenterNet& net) {
  double total = 0;
  for (const CenterNet::LayerCost& c : net.Cost()) total += c.mult_adds;
  return total;
}

CenterNetRuntime RuntimeArg(const benchmark::State& state) {
  return state.range(0) == 0 ? CenterNetRuntime::kXnnpack : CenterNetRuntime::kOpenCv;
}

// Arg: 0 XNNPACK (single-threaded runtime), 1 OpenCV (parallel inside).
void BM_CenterNetFrame800(benchmark::State& state) {
  const CenterNet net(DefaultCenterNetDir(), RuntimeArg(state));
  const Image8 frame = Frame800();
  for (auto _ : state) {
    auto d = net.Detect(frame, 0.3);
    benchmark::DoNotOptimize(d.data());
  }
  const double flops = 2 * MultiplyAdds(net);
  state.counters["GMAC"] = flops / 2e9;
  state.counters["GFLOPs"] =
      benchmark::Counter(flops * state.iterations() / 1e9, benchmark::Counter::kIsRate);
  state.SetLabel(CenterNetRuntimeName(RuntimeArg(state)));
}
BENCHMARK(BM_CenterNetFrame800)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

// Two callers at once on one network, as the detect stage's frames run: time per frame is the
// reported time / 2. Arg as above.
void BM_CenterNetTwoCallers(benchmark::State& state) {
  static std::unique_ptr<CenterNet> net;
  static Image8 frame;
  if (state.thread_index() == 0) {
    net = std::make_unique<CenterNet>(DefaultCenterNetDir(), RuntimeArg(state));
    frame = Frame800();
  }
  for (auto _ : state) {  // the loop starts once every thread is here
    auto d = net->Detect(frame, 0.3);
    benchmark::DoNotOptimize(d.data());
  }
  state.SetItemsProcessed(state.iterations());
  state.SetLabel(CenterNetRuntimeName(RuntimeArg(state)));
}
BENCHMARK(BM_CenterNetTwoCallers)
    ->Arg(0)
    ->Arg(1)
    ->Threads(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Arg: OpenCV's thread count.
void BM_CenterNetOpenCvThreads(benchmark::State& state) {
  const int before = cv::getNumThreads();
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const CenterNet net(DefaultCenterNetDir(), CenterNetRuntime::kOpenCv);
  const Image8 frame = Frame800();
  for (auto _ : state) {
    auto d = net.Detect(frame, 0.3);
    benchmark::DoNotOptimize(d.data());
  }
  cv::setNumThreads(before);
}
BENCHMARK(BM_CenterNetOpenCvThreads)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CenterNetLoad(benchmark::State& state) {
  for (auto _ : state) {
    CenterNet net(DefaultCenterNetDir());
    benchmark::DoNotOptimize(&net);
  }
}
BENCHMARK(BM_CenterNetLoad)->Unit(benchmark::kMillisecond)->UseRealTime();

int PrintCost() {
  const CenterNet net(DefaultCenterNetDir(), CenterNetRuntime::kOpenCv);
  const Image8 frame = Frame800();
  for (int i = 0; i < 5; ++i) net.Detect(frame, 0.3);  // warm, then profile the last pass
  double macs = 0, ms = 0;
  std::printf("%-14s %6s %12s %10s\n", "layer type", "layers", "M mult-adds", "ms");
  for (const CenterNet::LayerCost& c : net.Cost()) {
    std::printf("%-14s %6d %12.1f %10.2f\n", c.type.c_str(), c.layers, c.mult_adds / 1e6, c.ms);
    macs += c.mult_adds;
    ms += c.ms;
  }
  std::printf("%-14s %6s %12.1f %10.2f\n", "total", "", macs / 1e6, ms);
  return 0;
}

}  // namespace
}  // namespace sg3d

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--cost") == 0) return sg3d::PrintCost();
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
