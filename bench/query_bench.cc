// The query layer on a synthetic building (docs/CONVENTIONS.md, issue 7): for an 800×800 camera, the
// visible masks (first hits) ≤ 15 ms, every object's amodal mask (all hits) ≤ 100 ms after the
// scene is built, and spatial order for ~200 objects ≤ 50 ms. The building is the ground truth
// of `synth --seed 7 --rooms 40` (one storey, ~180 objects, ~0.25 M faces).
#include <benchmark/benchmark.h>

#include <filesystem>

#include "db/database.h"
#include "db/mesh_store.h"
#include "query/scene_query.h"
#include "raycast/raycast_scene.h"
#include "synth/synth.h"

namespace sg3d {
namespace {

struct Fixture {
  std::string dir;
  std::unique_ptr<db::Database> db;
  std::unique_ptr<query::SceneQuery> q;
  query::CameraSpec camera;
  Fixture() {
    dir = (std::filesystem::temp_directory_path() / "sg3d-query-bench").string();
    std::filesystem::remove_all(dir);
    SynthOptions s;
    s.seed = 7;
    s.rooms = 40;
    s.pano_width = 256;
    Synthesize(dir + "/scan", s);
    db = db::Database::Open(dir + "/scan/gt.db", db::Database::Mode::kExisting);
    q = std::make_unique<query::SceneQuery>(*db);
    // An 800×800, 90° pinhole camera at the first panorama's place, level.
    const query::CameraSpec pano = q->StoredCamera(1);
    const auto& p = pano.world_from_camera.position;
    camera = query::CameraFromJson("{\"position\": [" + std::to_string(p.x()) + ", " +
                                   std::to_string(p.y()) + ", " + std::to_string(p.z()) +
                                   "], \"yaw\": 30, \"fov\": 90, \"width\": 800, \"height\": 800}");
  }
  ~Fixture() {
    q.reset();
    db.reset();
    std::filesystem::remove_all(dir);
  }
};

Fixture& Get() {
  static Fixture f;
  return f;
}

// Every iteration a camera not yet cached (shifted by a micrometre).
query::CameraSpec Fresh(int64_t i) {
  query::CameraSpec c = Get().camera;
  c.world_from_camera.position.x() += 1e-6 * static_cast<double>(i);
  return c;
}

void BM_VisibleMasks(benchmark::State& state) {
  auto& f = Get();
  auto db = db::Database::Open(f.dir + "/scan/gt.db", db::Database::Mode::kExisting);
  const Mesh mesh = db::ReadMesh(*db);
  const RaycastScene scene(mesh);
  std::vector<RayHit> hits(800 * 800);
  for (auto _ : state) {
    scene.FirstHitsImage(f.camera.world_from_camera, f.camera.Pinhole(), hits.data());
    benchmark::DoNotOptimize(hits.data());
  }
}
BENCHMARK(BM_VisibleMasks)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_VisibilityAllAmodalMasks(benchmark::State& state) {
  auto& f = Get();
  int64_t i = 0;
  size_t objects = 0;
  for (auto _ : state) objects = f.q->Visibility(Fresh(++i)).size();
  state.counters["objects_hit"] = static_cast<double>(objects);
}
BENCHMARK(BM_VisibilityAllAmodalMasks)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_CachedVisibility(benchmark::State& state) {
  auto& f = Get();
  for (auto _ : state) benchmark::DoNotOptimize(f.q->Visibility(f.camera).size());
}
BENCHMARK(BM_CachedVisibility)->Unit(benchmark::kMicrosecond)->UseRealTime();

void BM_SpatialOrderPanorama(benchmark::State& state) {
  auto& f = Get();
  const query::CameraSpec pano = f.q->StoredCamera(1);  // a panorama sees every object
  size_t pairs = 0;
  for (auto _ : state) pairs = f.q->SpatialOrder(pano).size();
  state.counters["pairs"] = static_cast<double>(pairs);
}
BENCHMARK(BM_SpatialOrderPanorama)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_OneMask(benchmark::State& state) {
  auto& f = Get();
  const int64_t object = f.q->Visibility(f.camera).front().object_id;
  for (auto _ : state)
    benchmark::DoNotOptimize(f.q->Mask(f.camera, object, query::MaskKind::kAmodal));
}
BENCHMARK(BM_OneMask)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
