// Multi-view consistency on a synthetic building (docs/CONVENTIONS.md: visibility ≤ 50 ms per
// 2048×1024 panorama at 1 M triangles, measured in raycast_bench): the whole project stage for
// a building's panoramas, after ingest, frame, detect (oracle) and aggregate were run once; the
// rules of the building's structure (geometry/structure.h) on a scanner-like mesh.
#include <benchmark/benchmark.h>

#include <filesystem>

#include "db/database.h"
#include "geometry/structure.h"
#include "mvc/mvc_stage.h"
#include "pipeline/build.h"
#include "scan/scan.h"
#include "synth/synth.h"

namespace sg3d {
namespace {

void BM_ProjectStage(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "sg3d-mvc-bench").string();
  std::filesystem::remove_all(dir);
  SynthOptions s;
  s.seed = 3;
  s.rooms = 8;  // about 20 panoramas
  Synthesize(dir + "/scan", s);
  auto db = db::Database::Open(dir + "/b.db");
  BuildOptions b;
  b.ingest.scan_dir = dir + "/scan";
  b.until = "aggregate";
  RunBuild(*db, b, [](const std::string&) {});
  // Argument: pose refinement rounds (0: project from the registered poses; 2: the default).
  ProjectOptions options;
  options.mvc.refine_rounds = static_cast<int>(state.range(0));
  size_t panoramas = 0;
  for (auto _ : state) panoramas = RunStage(*db, "project", &RunProject, options).panoramas;
  state.counters["panoramas"] = static_cast<double>(panoramas);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_ProjectStage)
    ->Arg(0)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);

// The structure rules on a scanner-like mesh (about 2 M faces for 4 rooms at --scan-width 512):
// StructureFaces (what the project stage keeps out of objects), and StructureClasses (the same
// plus the rules for noise: wall planes, floor and ceiling heights, speckle), whose share of
// the project stage this gives.
void BM_Structure(benchmark::State& state) {
  const std::string dir = (std::filesystem::temp_directory_path() / "sg3d-structure-bench").string();
  std::filesystem::remove_all(dir);
  SynthOptions s;
  s.seed = 2;
  s.rooms = 4;
  s.pano_width = 512;
  s.mesh = "depth";
  Synthesize(dir + "/scan", s);
  const Mesh mesh = ReadScanMesh(ReadScan(dir + "/scan"));
  const bool classes = state.range(0) == 1;
  size_t n = 0;
  for (auto _ : state) {
    n = classes ? StructureClasses(mesh).size() : StructureFaces(mesh).size();
  }
  state.counters["faces"] = static_cast<double>(n);
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_Structure)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace
}  // namespace sg3d

BENCHMARK_MAIN();
