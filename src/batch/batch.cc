#include "batch/batch.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "datasets/formats.h"
#include "db/database.h"
#include "pipeline/stage_registry.h"
#include "sql/batch_sql.h"
#include "util/error.h"
#include "util/file_whole.h"
#include "util/json_fields.h"
#include "util/time.h"

extern char** environ;

namespace sg3d {

namespace fs = std::filesystem;
using Json = nlohmann::json;

namespace {

std::string Part(const BatchEntry& e) { return e.db + ".part"; }
std::string StatusPath(const BatchEntry& e) { return e.db + ".status.json"; }

void RemovePart(const BatchEntry& e) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(Part(e) + suffix, ec);
}

// Every stage of the registry has a run whose rows stand (none cleared by a later run). Opened
// for writing and checkpointed, so that closing it folds the WAL into the file and removes it:
// the file alone is then the whole database, safe to rename.
bool Complete(const std::string& db_path) {
  try {
    auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
    db->Exec("PRAGMA wal_checkpoint(TRUNCATE)");
    db::Statement s = db->Prepare(sql::kBatchStagesDone);
    std::set<std::string> done;
    while (s.Step()) done.insert(s.Text(0));
    for (const StageEntry& stage : DefaultStages().stages()) {
      if (!done.count(stage.name)) return false;
    }
    return true;
  } catch (const Error&) {
    return false;
  }
}

// The build's own error line from its log (the last "error:" line), else how it ended.
std::string ErrorOf(const std::string& log, int status) {
  std::ifstream in(log);
  std::string line, error;
  while (std::getline(in, line)) {
    if (line.find("error:") != std::string::npos) error = line;
  }
  if (!error.empty()) return error;
  if (WIFSIGNALED(status)) {
    return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
           strsignal(WTERMSIG(status)) + ")";
  }
  if (WIFEXITED(status)) return "exit status " + std::to_string(WEXITSTATUS(status));
  return "ended abnormally";
}

Json OutcomeJson(const BuildOutcome& o) {
  return {{"state", StateName(o.state)}, {"error", o.error}, {"attempts", o.attempts},
          {"wall_s", o.wall_s},          {"cpu_s", o.cpu_s}, {"finished_at", UtcNowIso8601()}};
}

// An exclusive flock on DB.lock, released when it goes (or the process dies).
class BuildLock {
 public:
  explicit BuildLock(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) Fail(path, ": cannot open the lock file: ", std::strerror(errno));
    held_ = ::flock(fd_, LOCK_EX | LOCK_NB) == 0;
  }
  ~BuildLock() { ::close(fd_); }
  BuildLock(const BuildLock&) = delete;
  BuildLock& operator=(const BuildLock&) = delete;
  bool held() const { return held_; }

 private:
  int fd_ = -1;
  bool held_ = false;
};

// Runs argv with stdout and stderr appended to `log`; returns its wait status and fills its
// wall and CPU (user + system) seconds.
int Spawn(const std::vector<std::string>& argv, const std::vector<std::string>& env,
          const std::string& log, double* wall_s, double* cpu_s) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args, envp;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  for (const std::string& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const auto start = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, args.data(), envp.data());
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) Fail(argv[0], ": cannot start: ", std::strerror(rc));
  int status = 0;
  struct rusage usage {};
  while (wait4(pid, &status, 0, &usage) < 0) {
    if (errno != EINTR) Fail(argv[0], ": wait failed: ", std::strerror(errno));
  }
  *wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  *cpu_s = usage.ru_utime.tv_sec + usage.ru_utime.tv_usec * 1e-6 + usage.ru_stime.tv_sec +
           usage.ru_stime.tv_usec * 1e-6;
  return status;
}

std::string Shell(const std::string& s) {
  if (!s.empty() && s.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789_-./=:,+@%") == std::string::npos) {
    return s;
  }
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

// A value that goes into a generated script: no control character (a newline would start a
// command of its own), and, on a #SBATCH line, which sbatch splits at white space and the shell
// never reads, no white space either. Fails naming what it is.
void CheckScriptValue(const std::string& value, const std::string& what, bool sbatch_line) {
  for (unsigned char c : value) {
    if (c < 0x20 || c == 0x7f) {
      Fail(what, ": '", value, "' holds a control character (a newline would be a command of ",
           "its own in the script); refused");
    }
    if (sbatch_line && c == ' ') {
      Fail(what, ": '", value, "' holds a space, which a #SBATCH line cannot carry");
    }
  }
}

}  // namespace

const char* StateName(BuildState state) {
  switch (state) {
    case BuildState::kComplete:
      return "complete";
    case BuildState::kFailed:
      return "failed";
    case BuildState::kLocked:
      return "locked";
    case BuildState::kMissing:
      break;
  }
  return "missing";
}

std::string SelfBinary() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  if (ec) Fail("/proc/self/exe: cannot find this program's binary: ", ec.message());
  return p.string();
}

std::vector<BatchEntry> ReadManifest(const std::string& path) {
  std::ifstream in(path);
  if (!in) Fail(path, ": cannot open the manifest");
  std::vector<BatchEntry> out;
  std::set<std::string> names, dbs;
  std::string line;
  for (size_t number = 1; std::getline(in, line); ++number) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    const json_fields::Ctx ctx{path + ":" + std::to_string(number), ""};
    const Json j = Json::parse(line, json_fields::DepthLimit(ctx.file), false);
    if (j.is_discarded()) Fail(ctx.file, ": not a JSON object (one building per line)");
    json_fields::Object(j, ctx);
    BatchEntry e;
    e.name = json_fields::String(json_fields::Required(j, ctx, "name"), ctx.Key("name"));
    e.source = json_fields::String(json_fields::Required(j, ctx, "source"), ctx.Key("source"));
    e.format = json_fields::String(json_fields::Required(j, ctx, "format"), ctx.Key("format"));
    e.db = json_fields::String(json_fields::Required(j, ctx, "db"), ctx.Key("db"));
    if (json_fields::Has(j, "options")) {
      const Json& o = json_fields::Array(j["options"], ctx.Key("options"));
      for (size_t i = 0; i < o.size(); ++i) {
        e.options.push_back(json_fields::String(o[i], ctx.Key("options").Index(i)));
      }
    }
    if (e.name.empty()) ctx.Key("name").FailMessage("must not be empty");
    if (e.db.empty()) ctx.Key("db").FailMessage("must not be empty");
    if (!names.insert(e.name).second) ctx.Key("name").FailMessage("'" + e.name + "' is used twice");
    if (!dbs.insert(e.db).second) ctx.Key("db").FailMessage("'" + e.db + "' is used twice");
    out.push_back(std::move(e));
  }
  if (out.empty()) Fail(path, ": the manifest lists no building");
  return out;
}

void WriteManifest(const std::string& path, const std::vector<BatchEntry>& entries) {
  std::string text;
  for (const BatchEntry& e : entries) {
    text += Json({{"name", e.name},
                  {"source", e.source},
                  {"format", e.format},
                  {"db", e.db},
                  {"options", e.options}})
                .dump() +
            "\n";
  }
  WriteFileWhole(path, text);
}

std::vector<BatchEntry> PlanBatch(const std::string& dataset_dir, const BatchPlanOptions& options) {
  if (!fs::is_directory(dataset_dir)) Fail(dataset_dir, ": no such folder");
  const DatasetFormat& format = FindDatasetFormat(DefaultDatasetFormats(), options.format);
  auto marker = [&](const fs::path& dir) { return format.marker(dir); };
  const fs::path db_dir = fs::absolute(options.db_dir.empty() ? fs::path(dataset_dir) / "db"
                                                              : fs::path(options.db_dir));
  std::vector<fs::path> dirs;
  for (const auto& e : fs::directory_iterator(dataset_dir)) {
    if (e.is_directory() && fs::exists(marker(e.path()))) dirs.push_back(e.path());
  }
  std::sort(dirs.begin(), dirs.end());
  if (dirs.empty()) {
    Fail(dataset_dir, ": no building folder in it holds ", marker(fs::path("NAME")).string(),
         " (--format ", options.format, ")");
  }
  std::vector<BatchEntry> out;
  for (const fs::path& d : dirs) {
    BatchEntry e;
    e.name = d.filename().string();
    e.source = fs::canonical(d).string();
    e.format = options.format;
    e.db = (db_dir / (e.name + ".db")).string();
    e.options = options.build_options;
    out.push_back(std::move(e));
  }
  return out;
}

BuildOutcome StatusOf(const BatchEntry& entry) {
  BuildOutcome o;
  std::ifstream in(StatusPath(entry));
  const Json j = in ? Json::parse(in, json_fields::DepthLimit(StatusPath(entry)), false) : Json();
  if (j.is_object()) {
    o.error = j.value("error", "");
    o.attempts = j.value("attempts", 0);
    o.wall_s = j.value("wall_s", 0.0);
    o.cpu_s = j.value("cpu_s", 0.0);
  }
  if (fs::exists(entry.db)) {
    o.state = BuildState::kComplete;
    o.error.clear();
    return o;
  }
  if (fs::exists(entry.db + ".lock")) {
    BuildLock lock(entry.db + ".lock");
    if (!lock.held()) {
      o.state = BuildState::kLocked;
      return o;
    }
  }
  o.state = j.is_object() && j.value("state", "") == "failed" ? BuildState::kFailed
                                                              : BuildState::kMissing;
  return o;
}

BuildOutcome RunOne(const BatchEntry& entry, const RunOneOptions& options) {
  BuildOutcome o;
  if (fs::exists(entry.db)) {
    o = StatusOf(entry);
    o.skipped = true;
    return o;
  }
  fs::create_directories(fs::path(entry.db).parent_path());
  BuildLock lock(entry.db + ".lock");
  if (!lock.held()) {
    o.state = BuildState::kLocked;
    return o;
  }
  if (fs::exists(entry.db)) {  // finished by another builder while we waited for the lock
    o = StatusOf(entry);
    o.skipped = true;
    return o;
  }
  const std::string sg3d = options.sg3d.empty() ? SelfBinary() : options.sg3d;
  std::vector<std::string> argv = {sg3d,        "build",      entry.source,
                                   "--format",  entry.format, "--db",
                                   Part(entry), "--work-dir", entry.db + ".sources"};
  argv.insert(argv.end(), entry.options.begin(), entry.options.end());
  std::vector<std::string> env;
  for (char** e = environ; *e; ++e) {
    if (std::strncmp(*e, "SG3D_THREADS=", 13) != 0) env.emplace_back(*e);
  }
  if (options.threads > 0) env.push_back("SG3D_THREADS=" + std::to_string(options.threads));
  const std::string log = entry.db + ".log";
  for (int attempt = 1; attempt <= 1 + std::max(0, options.retries); ++attempt) {
    RemovePart(entry);
    {
      std::ofstream header(log, std::ios::app);
      header << "== sg3d batch: " << entry.name << ", attempt " << attempt << ", "
             << UtcNowIso8601() << "\n";
      for (const std::string& a : argv) header << Shell(a) << ' ';
      header << "\n";
    }
    o.attempts = attempt;
    const int status = Spawn(argv, env, log, &o.wall_s, &o.cpu_s);
    if (WIFEXITED(status) && WEXITSTATUS(status) == 0) {
      if (Complete(Part(entry))) {
        fs::rename(Part(entry), entry.db);
        RemovePart(entry);  // what a reader's connection may have left (-shm)
        o.state = BuildState::kComplete;
        o.error.clear();
        break;
      }
      o.error = "the build ended without running every stage";
    } else {
      o.error = ErrorOf(log, status);
    }
    o.state = BuildState::kFailed;
  }
  if (o.state == BuildState::kFailed) RemovePart(entry);
  WriteFileWhole(StatusPath(entry), OutcomeJson(o).dump(1) + "\n");
  return o;
}

BatchReport RunBatch(const std::vector<BatchEntry>& entries, const BatchRunOptions& options) {
  if (options.jobs < 1) Fail("--jobs: must be at least 1");
  RunOneOptions build = options.build;
  if (build.threads == 0) {
    build.threads =
        std::max(1, static_cast<int>(std::thread::hardware_concurrency()) / options.jobs);
  }
  if (build.sg3d.empty()) build.sg3d = SelfBinary();
  BatchReport report;
  report.outcomes.resize(entries.size());
  const auto start = std::chrono::steady_clock::now();
  std::mutex mutex;
  size_t next = 0, finished = 0;
  double built_wall = 0;
  auto elapsed = [&] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  // done / failed / left, CPU-hours, and the time left at the mean wall time of a build.
  auto progress = [&](bool last) {
    const size_t left = entries.size() - finished;
    const size_t done = report.built + report.skipped;
    std::string eta = "";
    if (left > 0 && report.built > 0) {
      const double per = built_wall / report.built;
      char b[64];
      std::snprintf(b, sizeof b, ", about %.0f s left",
                    per * std::ceil(static_cast<double>(left) / options.jobs));
      eta = b;
    }
    std::fprintf(stderr,
                 "batch: %zu/%zu done (%zu built, %zu already), %zu failed, %zu left, "
                 "%.3f CPU-hours, %.0f s%s%s\n",
                 done, entries.size(), report.built, report.skipped, report.failed, left,
                 report.cpu_s / 3600.0, elapsed(), eta.c_str(), last ? "" : "");
  };
  auto worker = [&] {
    for (;;) {
      size_t i;
      {
        std::lock_guard<std::mutex> l(mutex);
        if (next >= entries.size()) return;
        i = next++;
      }
      BuildOutcome o;
      try {
        o = RunOne(entries[i], build);
      } catch (const Error& e) {
        o.state = BuildState::kFailed;
        o.error = e.what();
      }
      std::lock_guard<std::mutex> l(mutex);
      report.outcomes[i] = o;
      ++finished;
      if (o.skipped) {
        ++report.skipped;
      } else if (o.state == BuildState::kComplete) {
        ++report.built;
        built_wall += o.wall_s;
      } else if (o.state == BuildState::kLocked) {
        ++report.locked;
      } else {
        ++report.failed;
      }
      if (!o.skipped) report.cpu_s += o.cpu_s;
      if (o.state == BuildState::kFailed) {
        std::fprintf(stderr, "batch: %s failed after %d attempt(s): %s\n", entries[i].name.c_str(),
                     o.attempts, o.error.c_str());
      }
      progress(finished == entries.size());
    }
  };
  std::vector<std::thread> threads;
  for (int j = 0; j < std::min<int>(options.jobs, static_cast<int>(entries.size())); ++j) {
    threads.emplace_back(worker);
  }
  for (std::thread& t : threads) t.join();
  report.wall_s = elapsed();
  return report;
}

std::string SlurmScript(const std::string& manifest, size_t count, const SlurmOptions& o) {
  const std::string m = fs::absolute(manifest).string();
  const std::string logs = o.log_dir.empty() ? m + ".logs" : fs::absolute(o.log_dir).string();
  const std::string sg3d = o.sg3d.empty() ? SelfBinary() : o.sg3d;
  CheckScriptValue(m, "the manifest's path", false);
  CheckScriptValue(sg3d, "--sg3d", false);
  CheckScriptValue(logs, o.log_dir.empty() ? "the log folder (MANIFEST.logs; give --log-dir)"
                                           : "--log-dir", true);
  CheckScriptValue(o.mem, "--mem", true);
  CheckScriptValue(o.time, "--time", true);
  CheckScriptValue(o.partition, "--partition", true);
  std::ostringstream s;
  s << "#!/bin/bash\n"
    << "# sg3d batch: one Slurm array task per building of " << m << " (docs/BATCH.md).\n"
    << "# Submit: sbatch " << Shell(m + ".slurm") << "\n"
    << "# Resubmit the failed ones: sbatch --array=$(" << Shell(sg3d) << " batch status "
    << Shell(m) << " --array) " << Shell(m + ".slurm") << "\n"
    << "#SBATCH --job-name=sg3d-batch\n"
    << "#SBATCH --array=1-" << count << "\n"
    << "#SBATCH --cpus-per-task=" << o.cpus_per_task << "\n"
    << "#SBATCH --mem=" << o.mem << "\n"
    << "#SBATCH --time=" << o.time << "\n";
  if (!o.partition.empty()) s << "#SBATCH --partition=" << o.partition << "\n";
  s << "#SBATCH --output=" << logs << "/%a.out\n"
    << "set -eu\n"
    << "exec " << Shell(sg3d) << " batch run-one " << Shell(m)
    << " --index \"$SLURM_ARRAY_TASK_ID\" --threads \"${SLURM_CPUS_PER_TASK:-" << o.cpus_per_task
    << "}\"\n";
  return s.str();
}

std::string ParallelCommand(const std::string& manifest, size_t count, int jobs,
                            const std::string& sshlogin, const std::string& sg3d_binary) {
  const std::string m = fs::absolute(manifest).string();
  const std::string sg3d = sg3d_binary.empty() ? SelfBinary() : sg3d_binary;
  CheckScriptValue(m, "the manifest's path", false);
  CheckScriptValue(sg3d, "--sg3d", false);
  CheckScriptValue(sshlogin, "--sshlogin", false);
  // GNU parallel joins its command's words and gives them to a shell again: -q quotes them for
  // that shell, so the words quoted here for the shell reading this line stay one word each.
  std::ostringstream s;
  s << "parallel -q --jobs " << jobs << " --joblog " << Shell(m + ".joblog");
  if (!sshlogin.empty()) s << " --sshlogin " << Shell(sshlogin);
  s << " " << Shell(sg3d) << " batch run-one " << Shell(m) << " --index {} ::: $(seq 1 " << count
    << ")";
  return s.str();
}

std::string ArraySpec(const std::vector<size_t>& indices) {
  std::string out;
  for (size_t i = 0; i < indices.size();) {
    size_t j = i;
    while (j + 1 < indices.size() && indices[j + 1] == indices[j] + 1) ++j;
    if (!out.empty()) out += ",";
    out += std::to_string(indices[i]);
    if (j > i) out += "-" + std::to_string(indices[j]);
    i = j + 1;
  }
  return out;
}

}  // namespace sg3d
