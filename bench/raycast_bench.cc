// Hot paths of the foundation: Embree first hits for a whole panorama, all hits for a pinhole
// camera, BVH build, PLY reading and the mesh table, on a synthetic building subdivided to about
// 1 M triangles (docs/CONVENTIONS.md budgets: first hits ≤ 50 ms per 2048×1024 panorama at 1 M triangles
// on 2 threads; all hits of one 800×800 camera ≤ 100 ms).
#include <benchmark/benchmark.h>

#include <filesystem>
#include <map>

#include "db/database.h"
#include "db/mesh_store.h"
#include "raycast/raycast_scene.h"
#include "scan/mesh_io.h"
#include "synth/building.h"
#include "synth/render.h"

namespace sg3d {
namespace {

// Splits every triangle into four at its edge midpoints (shared midpoints), `levels` times.
Mesh Subdivide(const Mesh& in, int levels) {
  Mesh m = in;
  for (int l = 0; l < levels; ++l) {
    Mesh out;
    out.vertices = m.vertices;
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> mid;
    auto midpoint = [&](uint32_t a, uint32_t b) {
      auto key = std::minmax(a, b);
      auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      const uint32_t id = static_cast<uint32_t>(out.vertices.size() / 3);
      for (int k = 0; k < 3; ++k) {
        out.vertices.push_back(0.5f * (m.vertices[3 * a + k] + m.vertices[3 * b + k]));
      }
      mid.emplace(key, id);
      return id;
    };
    for (size_t f = 0; f < m.NumFaces(); ++f) {
      const uint32_t a = m.faces[3 * f], b = m.faces[3 * f + 1], c = m.faces[3 * f + 2];
      const uint32_t ab = midpoint(a, b), bc = midpoint(b, c), ca = midpoint(c, a);
      out.faces.insert(out.faces.end(), {a, ab, ca, ab, b, bc, ca, bc, c, ab, bc, ca});
    }
    m = std::move(out);
  }
  return m;
}

struct World {
  Random random{3};
  synth::BuildingOptions options;
  synth::Building building{&random, options};
  Mesh big;
  std::unique_ptr<RaycastScene> scene;
  World() {
    synth::GenerateBuilding(options, &random, &building);
    big = Subdivide(building.builder.mesh(), 2);
    scene = std::make_unique<RaycastScene>(big);
  }
};

World& TheWorld() {
  static World world;
  return world;
}

void BM_PanoramaFirstHits(benchmark::State& state) {
  World& w = TheWorld();
  const auto rays =
      RaycastScene::PanoramaRays(w.building.cameras[0].pose, EquirectangularModel(2048, 1024));
  std::vector<RayHit> hits(rays.size());
  for (auto _ : state) {
    w.scene->FirstHits(rays.data(), rays.size(), hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["triangles"] = static_cast<double>(w.big.NumFaces());
  state.counters["rays/s"] = benchmark::Counter(static_cast<double>(rays.size()),
                                                benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(BM_PanoramaFirstHits)->Unit(benchmark::kMillisecond)->UseRealTime();

// The same panorama cast in 4 × 4 tiles with rays generated inside the packets.
void BM_PanoramaFirstHitsTiled(benchmark::State& state) {
  World& w = TheWorld();
  const EquirectangularModel model(2048, 1024);
  std::vector<RayHit> hits(2048 * 1024);
  for (auto _ : state) {
    w.scene->FirstHitsImage(w.building.cameras[0].pose, model, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["triangles"] = static_cast<double>(w.big.NumFaces());
}
BENCHMARK(BM_PanoramaFirstHitsTiled)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PanoramaRayGeneration(benchmark::State& state) {
  World& w = TheWorld();
  for (auto _ : state) {
    auto rays =
        RaycastScene::PanoramaRays(w.building.cameras[0].pose, EquirectangularModel(2048, 1024));
    benchmark::DoNotOptimize(rays.data());
  }
}
BENCHMARK(BM_PanoramaRayGeneration)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_PinholeAllHits800(benchmark::State& state) {
  World& w = TheWorld();
  const auto rays =
      RaycastScene::PinholeRays(w.building.cameras[0].pose, PinholeModel::FromFov(800, M_PI / 2));
  std::vector<uint32_t> offsets;
  std::vector<RayHit> hits;
  for (auto _ : state) {
    w.scene->AllHits(rays.data(), rays.size(), &offsets, &hits);
    benchmark::DoNotOptimize(hits.data());
  }
  state.counters["hits/ray"] = static_cast<double>(hits.size()) / rays.size();
}
BENCHMARK(BM_PinholeAllHits800)->Unit(benchmark::kMillisecond)->UseRealTime();

// A ScanNet-sized posed image (1296 x 968, 58 degrees), first hits of every pixel: an ideal
// lens (separable directions) against ScanNet's k1 -0.05 lens (a table of undistorted rays,
// made once per cast), arg 0 and 1.
void BM_PinholeImageFirstHits(benchmark::State& state) {
  World& w = TheWorld();
  const double f = 0.5 * 1296 / std::tan(0.5 * 58 * M_PI / 180);
  Distortion lens;
  if (state.range(0)) lens.k1 = -0.05;
  const PinholeModel model(1296, 968, f, f, 648, 484, lens);
  std::vector<RayHit> hits(static_cast<size_t>(1296) * 968);
  for (auto _ : state) {
    w.scene->FirstHitsImage(w.building.cameras[0].pose, model, hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
}
BENCHMARK(BM_PinholeImageFirstHits)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_BuildScene(benchmark::State& state) {
  World& w = TheWorld();
  for (auto _ : state) {
    RaycastScene scene(w.big);
    benchmark::DoNotOptimize(&scene);
  }
  state.counters["triangles"] = static_cast<double>(w.big.NumFaces());
}
BENCHMARK(BM_BuildScene)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_RenderPanorama(benchmark::State& state) {
  World& w = TheWorld();
  const RaycastScene scene(w.building.builder.mesh());
  for (auto _ : state) {
    auto r = synth::RenderImage(w.building, scene, w.building.cameras[0].pose,
                                EquirectangularModel(2048, 1024));
    benchmark::DoNotOptimize(r.bgr.data());
  }
}
BENCHMARK(BM_RenderPanorama)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_ReadBinaryPly(benchmark::State& state) {
  World& w = TheWorld();
  const std::string path = (std::filesystem::temp_directory_path() / "sg3d-bench.ply").string();
  WritePly(w.big, path);
  for (auto _ : state) {
    Mesh m = ReadMesh(path);
    benchmark::DoNotOptimize(m.faces.data());
  }
  std::filesystem::remove(path);
  state.counters["triangles"] = static_cast<double>(w.big.NumFaces());
}
BENCHMARK(BM_ReadBinaryPly)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_MeshTableRoundTrip(benchmark::State& state) {
  World& w = TheWorld();
  const std::string path = (std::filesystem::temp_directory_path() / "sg3d-bench.db").string();
  for (auto _ : state) {
    for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path + s);
    auto db = db::Database::Open(path);
    db->Exec("INSERT INTO building (id, name) VALUES (1, 'bench')");
    db::WriteMesh(*db, 1, w.big, "bench");
    Mesh m = db::ReadMesh(*db);
    benchmark::DoNotOptimize(m.faces.data());
  }
  for (const char* s : {"", "-wal", "-shm"}) std::filesystem::remove(path + s);
}
BENCHMARK(BM_MeshTableRoundTrip)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
