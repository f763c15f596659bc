// sg3d demo: a synthetic building through the whole pipeline, its graph shown, scored, queried,
// drawn and exported (README, "Set-up").
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/parse.h"
#include "db/info.h"
#include "db/table_text.h"
#include "eval/eval.h"
#include "export/export.h"
#include "plot/plot.h"
#include "query/extension.h"
#include "sql/demo_sql.h"
#include "util/error.h"

namespace sg3d::cli {

namespace {

// A demo block: its first comment line is the question, the rest the SQL.
void PrintQuestion(db::Database& db, std::string_view block) {
  std::string text(block);
  std::string question, query;
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(at, end - at);
    if (line.rfind("-- ", 0) == 0 && question.empty()) {
      question = line.substr(3);
    } else if (!line.empty()) {
      query += line + "\n";
    }
    at = end + 1;
  }
  std::printf("\n-- %s\n%s", question.c_str(), query.c_str());
  db::Statement s = db.Prepare(query);
  std::printf("%s", db::FormatTable(s, 20).c_str());
}

}  // namespace

int RunDemo(int argc, char** argv) {
  CLI::App app{
      "The main job end to end on a built-in default: synthesise a building, run the "
      "pipeline on it (ingest, frame, detect with the simulated oracle, aggregate, project, rooms, "
      "attributes, relations), evaluate it, answer a few questions in SQL and draw it.",
      "sg3d demo"};
  std::string out = "demo-out";
  SynthOptions o;
  BuildOptions b;
  app.add_option("--out", out, "output folder")->capture_default_str();
  AddSynthOptions(app, &o);
  AddBuildOptions(app, &b);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  b.ingest.scan_dir = (std::filesystem::path(out) / "scan").string();
  b.Check();
  const std::string db_path = (std::filesystem::path(out) / "building.db").string();
  std::printf("== synth (seed %llu)\n", static_cast<unsigned long long>(o.seed));
  PrintSynth(b.ingest.scan_dir, SynthesizeWithTruth(b.ingest.scan_dir, o));
  std::printf("\n== build\n");
  for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
  auto db = db::Database::Open(db_path, db::Database::Mode::kCreate);
  RunBuild(*db, b, [](const std::string& line) { std::printf("%s\n", line.c_str()); });
  std::printf("\n== info\n%s", db::InfoToText(db::ReadInfo(*db)).c_str());
  auto gt = db::Database::Open((std::filesystem::path(b.ingest.scan_dir) / "gt.db").string(),
                               db::Database::Mode::kReadOnly);
  std::printf("\n== eval against the ground truth (COCO, simulated detector)\n%s",
              EvalToText(Evaluate(*gt, *db, {})).c_str());
  std::printf("\n== the scene graph");
  db->Prepare(sql::kDemoAttachTruth).Run(gt->path());  // the true counts, beside ours
  for (std::string_view q :
       {sql::kDemoRoomsByCategory, sql::kDemoObjectsByClass, sql::kDemoRelationshipCounts}) {
    PrintQuestion(*db, q);
  }
  db->Exec(sql::kDemoDetachTruth);
  std::printf("\n== questions an analyst might ask");
  if (query::RegisterFunctions(db->RawHandle(), nullptr) != 0) {
    Fail(db_path, ": cannot register the query functions");
  }
  for (std::string_view q :
       {sql::kDemoRoomsWithBed, sql::kDemoLargerThanCouch, sql::kDemoChairsPerDiningRoom,
        sql::kDemoCameraSees, sql::kDemoWhatHidesWhat}) {
    PrintQuestion(*db, q);
  }
  std::printf("\n== pictures\n");
  db::Statement floors = db->Prepare(sql::kDemoFloorNumbers);
  while (floors.Step()) {
    const std::string png =
        (std::filesystem::path(out) / ("plan-floor-" + std::to_string(floors.Int(0)) + ".png"))
            .string();
    PlotFloorPlan(*db, static_cast<int>(floors.Int(0)), png);
    std::printf("floor plan: %s\n", png.c_str());
  }
  db::Statement pano = db->Prepare(sql::kDemoFirstPanorama);
  if (pano.Step()) {
    const std::string png =
        (std::filesystem::path(out) / (pano.Text(1) + "-instances.png")).string();
    PlotPanorama(*db, pano.Int(0), png);
    std::printf("panorama with instances: %s\n", png.c_str());
  }
  // A few training views: two 512 px pinhole views per panorama, COCO and JSON.
  {
    ExportOptions e;
    e.views = {"sample:2,size=512"};
    e.split = "train=0.8,val=0.2";
    e.force = true;
    const std::string dir = (std::filesystem::path(out) / "export").string();
    const ExportResult r = Export({db_path}, dir, e);
    std::printf(
        "\n== training data (sg3d export, docs/EXPORT.md)\n%zu views, %zu objects, %zu "
        "relationships: %s/coco/instances_train.json, %s/json/, %s/images/\n",
        r.views, r.objects, r.relationships, dir.c_str(), dir.c_str(), dir.c_str());
  }
  std::error_code ec;
  const auto module =
      std::filesystem::canonical("/proc/self/exe", ec).parent_path().parent_path() / "lib" / "sg3d";
  std::printf(
      "\nnext: sqlite3 %s \"SELECT class, count(*) FROM object GROUP BY 1\"\n"
      "      sqlite3 %s \".load %s\" \"SELECT * FROM occlusion(1) LIMIT 5\"\n"
      "      sg3d show %s object 1 --camera 1\n"
      "      sg3d serve %s --edit     # look at it in a browser, verify and correct\n",
      db_path.c_str(), db_path.c_str(), module.string().c_str(), db_path.c_str(), db_path.c_str());
  return 0;
}

}  // namespace sg3d::cli
