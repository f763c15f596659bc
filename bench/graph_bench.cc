// The graph stages on a large synthetic building (issue 6 budget: attributes and relationships
// of a 300-object building in ≤ 5 s): 2 storeys × 40 rooms, the ground truth's ~360 objects and
// 80 rooms on a ~0.5 M-face mesh, as written by `sg3d synth` into gt.db.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "attributes/attributes_stage.h"
#include "db/database.h"
#include "pipeline/build.h"
#include "relations/relations_stage.h"
#include "rooms/rooms_stage.h"
#include "synth/synth.h"

namespace sg3d {
namespace {

struct Fixture {
  std::string dir;
  std::unique_ptr<db::Database> db;
  Fixture() {
    dir = (std::filesystem::temp_directory_path() / "sg3d-graph-bench").string();
    std::filesystem::remove_all(dir);
    SynthOptions s;
    s.seed = 7;
    s.rooms = 40;
    s.floors = 2;
    s.pano_width = 256;  // the images do not matter here
    Synthesize(dir + "/scan", s);
    db = db::Database::Open(dir + "/scan/gt.db", db::Database::Mode::kExisting);
  }
  ~Fixture() {
    db.reset();
    std::filesystem::remove_all(dir);
  }
};

Fixture& Get() {
  static Fixture f;
  return f;
}

int64_t Count(db::Database& db, const char* sql) {
  db::Statement s = db.Prepare(sql);
  s.Step();
  return s.Int(0);
}

void BM_Rooms(benchmark::State& state) {
  auto& db = *Get().db;
  size_t rooms = 0;
  for (auto _ : state) rooms = RunStage(db, "rooms", &RunRooms, RoomsOptions{}).rooms;
  state.counters["rooms"] = static_cast<double>(rooms);
}
BENCHMARK(BM_Rooms)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_AttributesAndRelations(benchmark::State& state) {
  auto& db = *Get().db;
  for (auto _ : state) {
    RunStage(db, "attributes", &RunAttributes, AttributesOptions{});
    RunStage(db, "relations", &RunRelations, RelationsOptions{});
  }
  state.counters["objects"] = static_cast<double>(Count(db, "SELECT count(*) FROM object"));
  state.counters["rooms"] = static_cast<double>(Count(db, "SELECT count(*) FROM room"));
  state.counters["faces"] = static_cast<double>(Count(db, "SELECT face_count FROM mesh"));
}
BENCHMARK(BM_AttributesAndRelations)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Attributes(benchmark::State& state) {
  auto& db = *Get().db;
  for (auto _ : state) RunStage(db, "attributes", &RunAttributes, AttributesOptions{});
}
BENCHMARK(BM_Attributes)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

void BM_Relations(benchmark::State& state) {
  auto& db = *Get().db;
  for (auto _ : state) RunStage(db, "relations", &RunRelations, RelationsOptions{});
}
BENCHMARK(BM_Relations)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
