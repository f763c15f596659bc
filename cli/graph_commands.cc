// sg3d eval, info, migrate, check and plot: what a database holds, and how good it is.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/commands.h"
#include "cli/parse.h"
#include "db/info.h"
#include "db/readers.h"
#include "eval/eval.h"
#include "plot/check.h"
#include "plot/plot.h"
#include "util/error.h"

namespace sg3d::cli {

int RunEval(int argc, char** argv) {
  CLI::App app{
      "Evaluate a prediction database against a ground-truth database of the same scan "
      "by the COCO protocol (AP over IoU 0.50:0.05:0.95, AP50, AP75, AR@100), on "
      "panoramas (instance masks) and on the mesh (objects as face sets).",
      "sg3d eval"};
  std::string gt_path, pred_path;
  EvalOptions o;
  bool json = false;
  app.add_option("--gt", gt_path, "ground-truth database (e.g. a synthetic scan's gt.db)")
      ->required();
  app.add_option("--pred", pred_path, "prediction database")->required();
  app.add_option("--stage", o.stage,
                 "instances to evaluate: project, aggregate (default: the latest present)");
  app.add_flag("--accepted-only", o.accepted_only,
               "only the objects people accepted (object.review, sg3d serve --edit)");
  std::vector<std::string> seen_by_paths;
  app.add_option("--seen-by", seen_by_paths,
                 "a database of the same mesh (another capture's gt.db) whose cameras' views "
                 "count too: the mesh is scored on faces the truth's or its cameras see "
                 "(repeatable)");
  app.add_flag("--json", json, "print one JSON object");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto gt = db::Database::Open(gt_path, db::Database::Mode::kReadOnly);
  auto pred = db::Database::Open(pred_path, db::Database::Mode::kReadOnly);
  std::vector<std::unique_ptr<db::Database>> seen_by;
  for (const std::string& p : seen_by_paths) {
    seen_by.push_back(db::Database::Open(p, db::Database::Mode::kReadOnly));
    o.seen_by.push_back(seen_by.back().get());
  }
  const EvalReport r = Evaluate(*gt, *pred, o);
  std::cout << (json ? EvalToJson(r) + "\n" : EvalToText(r));
  return 0;
}

int RunInfo(int argc, char** argv) {
  CLI::App app{"Row counts per table, schema version and stage history of a database.",
               "sg3d info"};
  std::string db_path;
  bool json = false;
  app.add_option("DB", db_path, "database file")->required();
  app.add_flag("--json", json, "print one JSON object");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const db::DatabaseInfo info = db::ReadInfo(*db);
  std::cout << (json ? db::InfoToJson(info) + "\n" : db::InfoToText(info));
  return 0;
}

int RunMigrate(int argc, char** argv) {
  CLI::App app{
      "Upgrade a database to this sg3d's schema in one transaction. Commands that only read "
      "(info, show, mask, plot, eval, frames export) never write, so they refuse a schema "
      "too old to read as it is; commands that write upgrade it themselves.",
      "sg3d migrate"};
  std::string db_path;
  app.add_option("DB", db_path, "database file")->required();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  std::printf("%s: schema version %d\n", db_path.c_str(), db->SchemaVersion());
  return 0;
}

int RunCheck(int argc, char** argv) {
  CLI::App app{
      "Check each panorama's registration against the mesh (docs/CHECK.md): the rotation that "
      "best aligns the mesh's depth and crease edges, cast from the pose, with the image's own "
      "edges, in degrees and pixels; cameras above --flag-deg are flagged, and posed images "
      "whose depth images disagree with the mesh by over --flag-depth-m. --out writes "
      "overlays (image edges green, mesh edges red).",
      "sg3d check"};
  std::string db_path;
  std::optional<std::string> camera;
  bool json = false;
  CheckOptions o;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("--camera", camera, "only this panorama (name or id)");
  app.add_option("--out", o.overlay_dir, "folder for the overlay pictures");
  app.add_option("--flag-deg", o.flag_deg, "flag a camera misaligned by more than this, degrees")
      ->capture_default_str();
  app.add_option("--flag-depth-m", o.flag_depth_m,
                 "flag a posed image whose median depth residual is over this, m")
      ->capture_default_str();
  app.add_flag("--refined", o.use_refined, "check the project stage's refined poses instead");
  app.add_flag("--json", json, "print the result as JSON");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  if (camera) o.camera = db::FindCamera(*db, *camera);
  const std::vector<CameraCheck> checks = CheckRegistration(*db, o);
  size_t flagged = 0;
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const CameraCheck& c : checks) {
    flagged += c.flagged;
    j.push_back(nlohmann::ordered_json::parse(CheckToJson(c)));
  }
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%-16s %8s %10s %10s %12s\n", "camera", "samples", "misaligned", "(px)",
              "chamfer px");
  for (const CameraCheck& c : checks) {
    char depth[256] = "";
    if (c.depth_pixels) {
      std::snprintf(depth, sizeof depth, "  depth %.3f m, %.0f%% within 5 cm", c.depth_median_m,
                    100 * c.depth_within_5cm);
    } else if (!c.depth_note.empty()) {
      std::snprintf(depth, sizeof depth, "  depth %s", c.depth_note.c_str());
    }
    std::printf("%-16s %8zu %9.3f° %10.1f %5.2f → %4.2f%s%s\n", c.name.c_str(), c.edge_samples,
                c.misalignment_deg, c.misalignment_px, c.chamfer_px, c.chamfer_aligned_px, depth,
                c.flagged ? "  FLAGGED" : "");
  }
  std::printf(
      "%zu of %zu cameras flagged (misaligned by over %.2f deg, or depth off by over "
      "%.3f m)%s\n",
      flagged, checks.size(), o.flag_deg, o.flag_depth_m,
      o.overlay_dir.empty() ? "" : (", overlays in " + o.overlay_dir).c_str());
  return 0;
}

int RunPlot(int argc, char** argv) {
  CLI::App app{
      "Draw a floor plan (rooms by category, objects, cameras) or a panorama with its final "
      "instances, as PNG.",
      "sg3d plot"};
  std::string db_path, out, stage;
  std::optional<int> floor;
  std::optional<std::string> camera;
  PlanOptions plan;
  app.add_option("DB", db_path, "database file")->required();
  auto* f = app.add_option("--floor", floor, "floor number (0 = lowest)");
  app.add_option("--camera", camera, "camera name or id: its panorama with instances")->excludes(f);
  app.add_option("-o,--out", out, "PNG file to write")->required();
  app.add_option("--stage", stage, "instances to draw: project, aggregate or ground_truth");
  app.add_option("--scale", plan.pixels_per_metre, "plan pixels per metre")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (!floor && !camera) Fail("plot: give --floor N or --camera NAME");
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  if (floor) {
    PlotFloorPlan(*db, *floor, out, plan);
  } else {
    PlotPanorama(*db, db::FindCamera(*db, *camera), out, stage);
  }
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

}  // namespace sg3d::cli
