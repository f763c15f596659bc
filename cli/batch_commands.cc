// sg3d batch and sg3d catalog: whole datasets (docs/BATCH.md, docs/CATALOG.md).
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "batch/batch.h"
#include "catalog/catalog.h"
#include "cli/commands.h"
#include "cli/parse.h"
#include "datasets/formats.h"
#include "util/error.h"

namespace sg3d::cli {

namespace {

void PrintReport(const std::vector<BatchEntry>& entries, const std::vector<BuildOutcome>& rows) {
  std::printf("%-24s %-9s %8s %9s %9s  %s\n", "building", "state", "attempts", "wall s", "CPU s",
              "error");
  for (size_t i = 0; i < entries.size(); ++i) {
    const BuildOutcome& o = rows[i];
    std::string state = StateName(o.state);
    if (o.skipped) state += "*";
    std::printf("%-24s %-9s %8d %9.1f %9.1f  %s\n", entries[i].name.c_str(), state.c_str(),
                o.attempts, o.wall_s, o.cpu_s, o.error.c_str());
  }
}

// Fails with one line naming the failed buildings, if any.
void FailIfAny(const std::vector<BatchEntry>& entries, const std::vector<BuildOutcome>& rows) {
  std::string failed;
  size_t n = 0;
  for (size_t i = 0; i < entries.size(); ++i) {
    if (rows[i].state != BuildState::kFailed) continue;
    failed += (n++ ? ", " : "") + entries[i].name;
  }
  if (n) {
    Fail(n, " of ", entries.size(), " buildings failed: ", failed,
         " (their errors above; their logs beside their databases, DB.log)");
  }
}

}  // namespace

int RunBatch(int argc, char** argv) {
  CLI::App app{
      "Whole datasets (docs/BATCH.md): `plan` a manifest from a dataset folder, `run` it on this "
      "machine, or write a Slurm job-array script (`slurm`) or a GNU parallel command line "
      "(`parallel`) that run it elsewhere through `run-one`; `status` says where it stands.",
      "sg3d batch"};
  app.require_subcommand(1);
  std::string dir, manifest, format = "native", db_dir, sshlogin, sg3d_binary;
  std::vector<std::string> build_options;
  int jobs = 2, index = 0;
  RunOneOptions one;
  SlurmOptions slurm;
  bool array = false;

  CLI::App* plan = app.add_subcommand("plan", "a manifest of a dataset folder's buildings");
  plan->add_option("DIR", dir, "dataset folder: one building folder per building")->required();
  plan->add_option("--format", format, DatasetFormatNames(DefaultDatasetFormats()))
      ->capture_default_str();
  plan->add_option("--out", manifest, "the manifest to write")->required();
  plan->add_option("--db-dir", db_dir, "where the databases go (default DIR/db)");
  plan->add_option("BUILD_OPTIONS", build_options,
                   "after --: options given to every `sg3d build` (e.g. -- --detector centernet)");

  CLI::App* run = app.add_subcommand("run", "build the manifest's buildings on this machine");
  run->add_option("MANIFEST", manifest, "the manifest")->required();
  run->add_option("--jobs", jobs, "buildings built at once")->capture_default_str();
  run->add_option("--retries", one.retries, "a failed build is tried again this many times")
      ->capture_default_str();
  run->add_option("--threads", one.threads,
                  "worker threads of each build (0: the cores shared out among the jobs)")
      ->capture_default_str();

  CLI::App* run_one = app.add_subcommand("run-one", "build one building of the manifest");
  run_one->add_option("MANIFEST", manifest, "the manifest")->required();
  run_one->add_option("--index", index, "its line in the manifest, 1-based")->required();
  run_one->add_option("--retries", one.retries, "a failed build is tried again this many times")
      ->capture_default_str();
  run_one->add_option("--threads", one.threads, "worker threads of the build (0: all cores)")
      ->capture_default_str();

  CLI::App* status = app.add_subcommand("status", "each building's state, without building");
  status->add_option("MANIFEST", manifest, "the manifest")->required();
  status->add_flag("--array", array,
                   "print only the lines not complete, as a Slurm array spec (for resubmitting)");

  CLI::App* sl = app.add_subcommand("slurm", "write MANIFEST.slurm, a Slurm job-array script");
  sl->add_option("MANIFEST", manifest, "the manifest")->required();
  sl->add_option("--cpus-per-task", slurm.cpus_per_task, "cores of each task")
      ->capture_default_str();
  sl->add_option("--mem", slurm.mem, "memory of each task")->capture_default_str();
  sl->add_option("--time", slurm.time, "time limit of each task")->capture_default_str();
  sl->add_option("--partition", slurm.partition, "the partition (default: the cluster's)");
  sl->add_option("--log-dir", slurm.log_dir, "one log per task (default MANIFEST.logs)");
  sl->add_option("--sg3d", slurm.sg3d, "the sg3d binary on the nodes (default this one)");

  CLI::App* par = app.add_subcommand("parallel", "print the GNU parallel command line");
  par->add_option("MANIFEST", manifest, "the manifest")->required();
  par->add_option("--jobs", jobs, "buildings at once per machine")->capture_default_str();
  par->add_option("--sshlogin", sshlogin, "machines, as parallel's --sshlogin (shared folders)");
  par->add_option("--sg3d", sg3d_binary, "the sg3d binary on the machines (default this one)");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;

  if (plan->parsed()) {
    BatchPlanOptions o;
    o.format = format;
    o.db_dir = db_dir;
    o.build_options = build_options;
    const std::vector<BatchEntry> entries = PlanBatch(dir, o);
    WriteManifest(manifest, entries);
    std::printf("planned %zu buildings (%s) into %s; databases in %s\n", entries.size(),
                format.c_str(), manifest.c_str(),
                std::filesystem::path(entries[0].db).parent_path().c_str());
    return 0;
  }
  const std::vector<BatchEntry> entries = ReadManifest(manifest);
  if (run->parsed()) {
    BatchRunOptions o;
    o.jobs = jobs;
    o.build = one;
    const BatchReport r = RunBatch(entries, o);
    PrintReport(entries, r.outcomes);
    std::printf(
        "%zu built, %zu complete before, %zu failed, %zu built elsewhere now; "
        "%.3f CPU-hours in %.0f s (* : complete before this run)\n",
        r.built, r.skipped, r.failed, r.locked, r.cpu_s / 3600.0, r.wall_s);
    FailIfAny(entries, r.outcomes);
    return 0;
  }
  if (run_one->parsed()) {
    if (index < 1 || static_cast<size_t>(index) > entries.size()) {
      Fail("--index: ", index, " is not a line of ", manifest, " (1 to ", entries.size(), ")");
    }
    const BatchEntry& e = entries[index - 1];
    const BuildOutcome o = RunOne(e, one);
    std::printf("%s: %s%s (%d attempt(s), %.1f s, %.1f CPU s)%s%s\n", e.name.c_str(),
                StateName(o.state), o.skipped ? " before" : "", o.attempts, o.wall_s, o.cpu_s,
                o.error.empty() ? "" : ": ", o.error.c_str());
    if (o.state == BuildState::kFailed)
      Fail(e.name, ": failed: ", o.error, " (log: ", e.db, ".log)");
    return 0;
  }
  if (status->parsed()) {
    std::vector<BuildOutcome> rows;
    std::vector<size_t> open;
    for (size_t i = 0; i < entries.size(); ++i) {
      rows.push_back(StatusOf(entries[i]));
      if (rows.back().state != BuildState::kComplete) open.push_back(i + 1);
    }
    if (array) {
      std::printf("%s\n", ArraySpec(open).c_str());
      return 0;
    }
    PrintReport(entries, rows);
    std::printf("%zu of %zu complete\n", entries.size() - open.size(), entries.size());
    return 0;
  }
  if (sl->parsed()) {
    const std::string path = manifest + ".slurm";
    const std::string logs = slurm.log_dir.empty() ? manifest + ".logs" : slurm.log_dir;
    std::filesystem::create_directories(logs);
    FILE* f = std::fopen(path.c_str(), "w");
    if (!f) Fail(path, ": cannot write the script");
    const std::string text = SlurmScript(manifest, entries.size(), slurm);
    const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
    if (std::fclose(f) != 0 || !ok) Fail(path, ": write failed (disk full?)");
    std::filesystem::permissions(path, std::filesystem::perms::owner_exec,
                                 std::filesystem::perm_options::add);
    std::printf("wrote %s (%zu tasks); submit it with: sbatch %s\n", path.c_str(), entries.size(),
                path.c_str());
    return 0;
  }
  std::printf("%s\n",
              ParallelCommand(manifest, entries.size(), jobs, sshlogin, sg3d_binary).c_str());
  return 0;
}

int RunCatalog(int argc, char** argv) {
  CLI::App app{
      "Gather the graphs of building databases into one catalogue to query across buildings "
      "(docs/CATALOG.md): buildings, floors, rooms, objects, cameras, relationships, "
      "attributes and stage history under the same table and column names, with catalog_source "
      "naming each building's own database. Adding a database again replaces its rows.",
      "sg3d catalog"};
  std::string out, manifest;
  std::vector<std::string> dbs;
  app.add_option("OUT", out, "the catalogue (created if missing)")->required();
  app.add_option("DB", dbs, "building databases");
  app.add_option("--manifest", manifest, "add the complete buildings of a batch manifest");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (!manifest.empty()) {
    std::string left;
    size_t n = 0;
    for (const BatchEntry& e : ReadManifest(manifest)) {
      const BuildOutcome o = StatusOf(e);
      if (o.state == BuildState::kComplete) {
        dbs.push_back(e.db);
      } else {
        left += std::string(n++ ? "; " : "") + e.name + " (" + StateName(o.state) +
                (o.error.empty() ? "" : ": " + o.error) + ")";
      }
    }
    if (n) std::fprintf(stderr, "catalog: left out %zu buildings not built: %s\n", n, left.c_str());
  }
  if (dbs.empty()) Fail("catalog: no building database to add (give DB... or --manifest)");
  const CatalogResult r = AddToCatalog(out, dbs);
  std::printf(
      "catalogue %s: %zu added, %zu replaced; it holds %zu buildings, %zu rooms, %zu "
      "objects, %zu cameras\n",
      out.c_str(), r.added, r.replaced, r.buildings, r.rooms, r.objects, r.cameras);
  return 0;
}

}  // namespace sg3d::cli
