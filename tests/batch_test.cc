// sg3d batch (docs/BATCH.md) through the real binary: a manifest planned from a dataset folder,
// built here with failures, retries, kills and two runners at once; the Slurm script, the GNU
// parallel line and the manifest's error paths.
#include "batch/batch.h"

#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "db/database.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using testing::ErrorOf;
using testing::ReadFile;
using testing::RunCommand;
using testing::RunSg3d;
using testing::ShellQuote;
using testing::TempDir;
using testing::WriteFile;

class Batch : public ::testing::Test {
 protected:
  // Three small synthetic buildings in a dataset folder, and a folder that is no building.
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    for (int i = 1; i <= 3; ++i) {
      const auto r = RunSg3d("synth --out " + ShellQuote(Dataset() + "/b" + std::to_string(i)) +
                             " --seed " + std::to_string(i) + " --rooms 2 --pano-width 256");
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    fs::create_directories(Dataset() + "/notes");
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string Dataset() { return dir_->path() + "/dataset"; }
  // A manifest of the dataset whose databases go to `db_dir`.
  static std::string Plan(const std::string& db_dir) {
    const std::string manifest = db_dir + ".jsonl";
    const auto r =
        RunSg3d("batch plan " + ShellQuote(Dataset()) + " --out " + ShellQuote(manifest) +
                " --db-dir " + ShellQuote(db_dir) + " -- --frames cube6");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return manifest;
  }
  static int64_t StagesDone(const std::string& db) {
    auto d = db::Database::Open(db, db::Database::Mode::kReadOnly);
    db::Statement s =
        d->Prepare("SELECT count(DISTINCT stage) FROM stage_run WHERE cleared_by IS NULL");
    s.Step();
    return s.Int(0);
  }
  static size_t Count(const std::string& text, const std::string& what) {
    size_t n = 0;
    for (size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
    return n;
  }
  static TempDir* dir_;
};
TempDir* Batch::dir_ = nullptr;

// The plan finds the three buildings (not the folder without scan.json); a bad scan fails twice
// (one retry) with its own error line, and the other two are built all the same; the next run
// builds only what is missing.
TEST_F(Batch, AFailureStopsNoOtherBuildingAndTheNextRunResumes) {
  const std::string db_dir = dir_->path() + "/db1";
  const std::string manifest = Plan(db_dir);
  const std::vector<BatchEntry> entries = ReadManifest(manifest);
  ASSERT_EQ(entries.size(), 3u);
  EXPECT_EQ(entries[1].name, "b2");
  EXPECT_EQ(entries[1].options, (std::vector<std::string>{"--frames", "cube6"}));
  EXPECT_EQ(entries[1].db, db_dir + "/b2.db");

  const std::string scan = Dataset() + "/b2/scan.json";
  const std::string good = ReadFile(scan);
  WriteFile(scan, "{\"version\": 1}\n");
  const auto r = RunSg3d("batch run " + ShellQuote(manifest) + " --jobs 2");
  WriteFile(scan, good);
  EXPECT_NE(r.exit_code, 0);
  EXPECT_NE(r.err.find("1 of 3 buildings failed: b2"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("batch: b2 failed after 2 attempt(s)"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("CPU-hours"), std::string::npos);  // the progress line
  EXPECT_EQ(StagesDone(db_dir + "/b1.db"), 8);
  EXPECT_EQ(StagesDone(db_dir + "/b3.db"), 8);
  EXPECT_FALSE(fs::exists(db_dir + "/b2.db"));
  EXPECT_FALSE(fs::exists(db_dir + "/b2.db.part"));
  EXPECT_FALSE(fs::exists(db_dir + "/b1.db.part"));
  const json status = json::parse(ReadFile(db_dir + "/b2.db.status.json"));
  EXPECT_EQ(status["state"], "failed");
  EXPECT_EQ(status["attempts"], 2);
  EXPECT_NE(status["error"].get<std::string>().find("scan.json"), std::string::npos);
  EXPECT_EQ(Count(ReadFile(db_dir + "/b2.db.log"), "== sg3d batch: b2, attempt"), 2u);
  // Status says the same without building; --array lists what is left for a resubmission.
  const auto st = RunSg3d("batch status " + ShellQuote(manifest) + " --array");
  EXPECT_EQ(st.out, "2\n");

  const auto before = fs::last_write_time(db_dir + "/b1.db");
  const auto again = RunSg3d("batch run " + ShellQuote(manifest) + " --jobs 2");
  ASSERT_EQ(again.exit_code, 0) << again.err;
  EXPECT_NE(again.out.find("1 built, 2 complete before, 0 failed"), std::string::npos) << again.out;
  EXPECT_EQ(fs::last_write_time(db_dir + "/b1.db"), before);  // not touched
  EXPECT_EQ(StagesDone(db_dir + "/b2.db"), 8);
  EXPECT_EQ(json::parse(ReadFile(db_dir + "/b2.db.status.json"))["state"], "complete");
  EXPECT_EQ(RunSg3d("batch status " + ShellQuote(manifest) + " --array").out, "\n");
}

// A build killed with SIGKILL halfway is tried again, and the database that results is whole;
// no half database is ever under the database's name.
TEST_F(Batch, AKilledBuildIsTriedAgainAndLeavesNoHalfDatabase) {
  const std::string db_dir = dir_->path() + "/db2";
  const std::string manifest = Plan(db_dir);
  // paper225 framing: long enough a build to be caught in the act.
  std::vector<BatchEntry> entries = ReadManifest(manifest);
  entries.resize(1);
  entries[0].options.clear();
  WriteManifest(manifest, entries);
  const std::string part = db_dir + "/b1.db.part";
  std::thread killer([&] {
    for (int i = 0; i < 600 && !fs::exists(part); ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    EXPECT_FALSE(fs::exists(db_dir + "/b1.db"));
    RunCommand("pkill -KILL -f " + ShellQuote(part + " --work-dir"));
  });
  const auto r = RunSg3d("batch run-one " + ShellQuote(manifest) + " --index 1");
  killer.join();
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(StagesDone(db_dir + "/b1.db"), 8);
  EXPECT_FALSE(fs::exists(part));
  EXPECT_EQ(json::parse(ReadFile(db_dir + "/b1.db.status.json"))["attempts"], 2);
  EXPECT_NE(r.out.find("b1: complete (2 attempt(s)"), std::string::npos) << r.out;
}

// Two runners on one manifest at once: each building is built once (its log holds one
// attempt), by whichever runner took its lock first; neither fails.
TEST_F(Batch, TwoRunnersOnOneManifestBuildEachBuildingOnce) {
  const std::string db_dir = dir_->path() + "/db3";
  const std::string manifest = Plan(db_dir);
  const std::string run =
      std::string(SG3D_BINARY) + " batch run " + ShellQuote(manifest) + " --jobs 1 --retries 0";
  const auto r = RunCommand("(" + run + " > " + ShellQuote(db_dir + ".a") + " 2>&1 & " + run +
                            " > " + ShellQuote(db_dir + ".b") +
                            " 2>&1; s=$?; wait $!; "
                            "exit $(( s + $? )))");
  EXPECT_EQ(r.exit_code, 0) << ReadFile(db_dir + ".a") << ReadFile(db_dir + ".b");
  for (const std::string b : {"b1", "b2", "b3"}) {
    EXPECT_EQ(StagesDone(db_dir + "/" + b + ".db"), 8) << b;
    EXPECT_EQ(Count(ReadFile(db_dir + "/" + b + ".db.log"), "attempt 1"), 1u) << b;
  }
}

TEST_F(Batch, SlurmScriptParallelLineAndArraySpecs) {
  const std::string db_dir = dir_->path() + "/db4";
  const std::string manifest = Plan(db_dir);
  const auto s = RunSg3d("batch slurm " + ShellQuote(manifest) + " --cpus-per-task 4 --mem 6G");
  ASSERT_EQ(s.exit_code, 0) << s.err;
  const std::string script = ReadFile(manifest + ".slurm");
  EXPECT_NE(script.find("#SBATCH --array=1-3\n"), std::string::npos) << script;
  EXPECT_NE(script.find("#SBATCH --cpus-per-task=4\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --mem=6G\n"), std::string::npos);
  EXPECT_NE(script.find("#SBATCH --output=" + manifest + ".logs/%a.out\n"), std::string::npos);
  EXPECT_NE(script.find("batch run-one " + manifest + " --index \"$SLURM_ARRAY_TASK_ID\""),
            std::string::npos);
  EXPECT_TRUE(fs::is_directory(manifest + ".logs"));
  const auto p =
      RunSg3d("batch parallel " + ShellQuote(manifest) + " --jobs 3 --sshlogin 2/node1,2/node2");
  EXPECT_NE(p.out.find("parallel -q --jobs 3 --joblog " + manifest +
                       ".joblog --sshlogin "
                       "2/node1,2/node2 "),
            std::string::npos)
      << p.out;
  EXPECT_NE(p.out.find("batch run-one " + manifest + " --index {} ::: $(seq 1 3)"),
            std::string::npos);
  // A newline in a path would be a command of its own in either script: refused, naming it.
  EXPECT_NE(ErrorOf([&] { SlurmScript("/x\ntouch INJECTED\n/m.jsonl", 3, {}); })
                .find("the manifest's path: '/x"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { ParallelCommand("/x\ny/m.jsonl", 3, 2, "", ""); })
                .find("holds a control character"),
            std::string::npos);
  SlurmOptions spaced;
  spaced.partition = "a b";
  EXPECT_NE(ErrorOf([&] { SlurmScript(manifest, 3, spaced); })
                .find("--partition: 'a b' holds a space, which a #SBATCH line cannot carry"),
            std::string::npos);
  EXPECT_EQ(ArraySpec({1, 2, 3, 5, 7, 8}), "1-3,5,7-8");
  EXPECT_EQ(ArraySpec({4}), "4");
  EXPECT_EQ(ArraySpec({}), "");
  // run-one of a line that is not there: one line, non-zero.
  const auto bad = RunSg3d("batch run-one " + ShellQuote(manifest) + " --index 4");
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--index: 4 is not a line of"), std::string::npos) << bad.err;
}

// For real on Slurm: a single-node cluster of Debian's slurm-wlm (munged, slurmctld, slurmd;
// tests/slurm/cluster), the manifest's job-array script submitted and waited for. A building
// that fails fails its task; resubmitting the array spec `batch status --array` prints builds
// it once its scan is mended.
TEST_F(Batch, SlurmArrayBuildsTheManifestAndResubmitsItsFailures) {
  TempDir cluster;
  const auto up = RunCommand(std::string(SG3D_SOURCE_DIR) + "/tests/slurm/cluster start " +
                             ShellQuote(cluster.path()));
  if (up.exit_code == 77) GTEST_SKIP() << up.err;
  ASSERT_EQ(up.exit_code, 0) << up.err;
  const std::string env = "SLURM_CONF=" + ShellQuote(cluster / "slurm.conf") + " ";
  struct Stop {
    std::string dir;
    ~Stop() { RunCommand(std::string(SG3D_SOURCE_DIR) + "/tests/slurm/cluster stop " + dir); }
  } stop{ShellQuote(cluster.path())};
  const std::string db_dir = dir_->path() + "/db5";
  const std::string manifest = Plan(db_dir);
  ASSERT_EQ(
      RunSg3d("batch slurm " + ShellQuote(manifest) + " --cpus-per-task 1 --mem 1G").exit_code, 0);
  const std::string scan = Dataset() + "/b2/scan.json";
  const std::string good = ReadFile(scan);
  WriteFile(scan, "{\"version\": 1}\n");
  const auto first = RunCommand(env + "sbatch --wait " + ShellQuote(manifest + ".slurm"));
  WriteFile(scan, good);
  EXPECT_NE(first.exit_code, 0);  // one task failed
  EXPECT_EQ(StagesDone(db_dir + "/b1.db"), 8);
  EXPECT_EQ(StagesDone(db_dir + "/b3.db"), 8);
  EXPECT_FALSE(fs::exists(db_dir + "/b2.db"));
  EXPECT_NE(ReadFile(manifest + ".logs/2.out").find("scan.json"), std::string::npos);
  EXPECT_NE(ReadFile(manifest + ".logs/1.out").find("b1: complete"), std::string::npos);
  const std::string left = RunSg3d("batch status " + ShellQuote(manifest) + " --array").out;
  ASSERT_EQ(left, "2\n");
  const auto again = RunCommand(env + "sbatch --wait --array=2 " + ShellQuote(manifest + ".slurm"));
  EXPECT_EQ(again.exit_code, 0) << again.err;
  EXPECT_EQ(StagesDone(db_dir + "/b2.db"), 8);
  EXPECT_EQ(RunSg3d("batch status " + ShellQuote(manifest) + " --array").out, "\n");
}

// The GNU parallel line, run as printed, builds the manifest, wherever it lies: a folder whose
// name holds a space, quotes and a shell command is one word to both shells, and runs nothing.
TEST_F(Batch, ParallelLineBuildsTheManifest) {
  if (RunCommand("command -v parallel").exit_code != 0) {
    GTEST_SKIP() << "GNU parallel is not installed (scripts/install-deps installs it)";
  }
  const std::string db_dir = dir_->path() + "/db6";
  const std::string planned = Plan(db_dir);
  TempDir cwd;
  const std::string hostile = cwd / "a b;touch INJECTED;'c'$(touch INJECTED2)";
  fs::create_directories(hostile);
  const std::string manifest = hostile + "/m.jsonl";
  fs::copy_file(planned, manifest);
  const auto line = RunSg3d("batch parallel " + ShellQuote(manifest) + " --jobs 2");
  ASSERT_EQ(line.exit_code, 0);
  const auto r = RunCommand("cd " + ShellQuote(cwd.path()) + " && bash -c " + ShellQuote(line.out));
  EXPECT_FALSE(fs::exists(cwd / "INJECTED")) << line.out;
  EXPECT_FALSE(fs::exists(cwd / "INJECTED2")) << line.out;
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const std::string b : {"b1", "b2", "b3"}) EXPECT_EQ(StagesDone(db_dir + "/" + b + ".db"), 8);
  EXPECT_EQ(Count(ReadFile(manifest + ".joblog"), "batch run-one"), 3u);
}

TEST_F(Batch, BadManifestsAndDatasetsAreRefusedNamingTheLine) {
  TempDir d;
  const std::string m = d / "m.jsonl";
  WriteFile(m,
            "{\"name\": \"a\", \"source\": \"/x\", \"format\": \"native\", \"db\": \"/a.db\"}\n"
            "not json\n");
  EXPECT_NE(ErrorOf([&] { ReadManifest(m); }).find("m.jsonl:2: not a JSON object"),
            std::string::npos);
  WriteFile(m, "{\"name\": \"a\", \"source\": \"/x\", \"format\": \"native\"}\n");
  EXPECT_NE(ErrorOf([&] { ReadManifest(m); }).find("m.jsonl:1"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadManifest(m); }).find("db"), std::string::npos);
  WriteFile(m,
            "{\"name\": \"a\", \"source\": \"/x\", \"format\": \"native\", \"db\": \"/a.db\"}\n"
            "{\"name\": \"a\", \"source\": \"/y\", \"format\": \"native\", \"db\": \"/b.db\"}\n");
  EXPECT_NE(ErrorOf([&] { ReadManifest(m); }).find("'a' is used twice"), std::string::npos);
  WriteFile(m, "\n");
  EXPECT_NE(ErrorOf([&] { ReadManifest(m); }).find("lists no building"), std::string::npos);
  BatchPlanOptions o;
  o.format = "gibson";
  EXPECT_NE(ErrorOf([&] { PlanBatch(Dataset(), o); }).find("holds NAME/mesh.obj"),
            std::string::npos);
  o.format = "laser";
  EXPECT_NE(ErrorOf([&] { PlanBatch(Dataset(), o); }).find("unknown dataset format 'laser'"),
            std::string::npos);
  const auto bad_threads = RunCommand("SG3D_THREADS=two " + std::string(SG3D_BINARY) + " info x");
  EXPECT_NE(bad_threads.exit_code, 0);
  EXPECT_NE(bad_threads.err.find("SG3D_THREADS: expected a positive integer, got 'two'"),
            std::string::npos)
      << bad_threads.err;
}

}  // namespace
}  // namespace sg3d
