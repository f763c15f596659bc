// Whole datasets (docs/BATCH.md): a manifest of buildings, made from a dataset folder, built as
// independent `sg3d build` processes on this machine (`sg3d batch run`), or one per task of a
// Slurm job array or a GNU parallel job (`sg3d batch run-one`), which both call the same code.
//
// Each building's files sit beside its database DB: DB.lock (flock: one builder at a time, on
// any machine that shares the folder), DB.log (the build's output), DB.status.json (the last
// outcome: state, error, attempts, wall and CPU seconds). A build writes DB.part and renames it
// to DB when every stage has run, so DB exists only when it is complete.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace sg3d {

struct BatchEntry {
  std::string name;                  // the building
  std::string source;                // its scan or dataset folder, absolute
  std::string format;                // native, gibson, 2d3ds, matterport, zind
  std::string db;                    // its database, absolute
  std::vector<std::string> options;  // further `sg3d build` options
};

// One JSON object per line: {"name", "source", "format", "db", "options": [...]}. Refuses,
// naming the file, the line and the field: a line that is not such an object, a name or
// database used twice.
std::vector<BatchEntry> ReadManifest(const std::string& path);
void WriteManifest(const std::string& path, const std::vector<BatchEntry>& entries);

struct BatchPlanOptions {
  std::string format = "native";
  std::string db_dir;                      // databases go here as NAME.db
  std::vector<std::string> build_options;  // given to every build
};
// The buildings of a dataset folder: each folder directly inside it that holds the format's
// marker file (native scan.json, gibson mesh.obj, 2d3ds 3d/semantic.obj, matterport
// house_segmentations/NAME.house, zind zind_data.json), by name. Refuses a folder with none.
std::vector<BatchEntry> PlanBatch(const std::string& dataset_dir, const BatchPlanOptions& options);

enum class BuildState { kComplete, kFailed, kMissing, kLocked };
const char* StateName(BuildState state);

struct BuildOutcome {
  BuildState state = BuildState::kMissing;
  std::string error;  // the build's error line, or how it died
  int attempts = 0;
  double wall_s = 0, cpu_s = 0;  // of the last attempt (the build process's user + system)
  bool skipped = false;          // complete before this run: nothing done
};

// What is known of a building without building it: complete (its database exists), failed
// (its status file says so), locked (a builder holds it now) or missing.
BuildOutcome StatusOf(const BatchEntry& entry);

struct RunOneOptions {
  int retries = 1;        // a failed build is tried again this many times
  int threads = 0;        // the build's worker threads (SG3D_THREADS); 0: all cores
  std::string sg3d = "";  // the sg3d binary; empty: this process's own
};
// Builds one building unless it is complete or locked: takes DB.lock, runs `sg3d build` into
// DB.part with its output in DB.log, renames DB.part to DB when it succeeds, writes
// DB.status.json, and tries a failed build again up to `retries` times.
BuildOutcome RunOne(const BatchEntry& entry, const RunOneOptions& options);

struct BatchRunOptions {
  int jobs = 2;
  RunOneOptions build;  // threads 0: the cores shared out among the jobs
};
struct BatchReport {
  std::vector<BuildOutcome> outcomes;  // in the manifest's order
  size_t built = 0, skipped = 0, failed = 0, locked = 0;
  double cpu_s = 0, wall_s = 0;
};
// Runs the manifest's buildings, `jobs` at a time, each as its own process: a failure never
// stops the others. Progress on stderr: done / failed / left, CPU-hours, time left.
BatchReport RunBatch(const std::vector<BatchEntry>& entries, const BatchRunOptions& options);

struct SlurmOptions {
  int cpus_per_task = 2;
  std::string mem = "8G";
  std::string time = "04:00:00";
  std::string partition;  // empty: the cluster's default
  std::string log_dir;    // one log per task (%a: array index); default MANIFEST.logs
  std::string sg3d;       // the sg3d binary the tasks run; default this process's own
};
// A Slurm job-array script: one task per manifest line running `sg3d batch run-one`. Paths are
// quoted for the shell; a path or value with a control character (anywhere) or a space (on a
// #SBATCH line) is refused, naming it.
std::string SlurmScript(const std::string& manifest, size_t count, const SlurmOptions& options);

// The GNU parallel command line running the manifest (--jobs, --sshlogin for many machines),
// every word quoted for the shell that reads it and for the one parallel runs (-q). Fails for a
// path or value with a control character, which no quoting carries safely.
std::string ParallelCommand(const std::string& manifest, size_t count, int jobs,
                            const std::string& sshlogin, const std::string& sg3d);

// The 1-based manifest lines of the failed (or not yet complete) buildings as a Slurm array
// spec ("2,5-7"), for resubmitting them.
std::string ArraySpec(const std::vector<size_t>& indices);

// This process's own binary (/proc/self/exe).
std::string SelfBinary();

}  // namespace sg3d
