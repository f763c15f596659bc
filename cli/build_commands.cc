// sg3d synth, ingest, convert, truth, build, frames and detect: scans in, graphs out.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/options.h"
#include "cli/parse.h"
#include "datasets/datasets.h"
#include "datasets/formats.h"
#include "detect/centernet.h"
#include "detect/frame_export.h"
#include "eval/truth.h"
#include "util/error.h"

namespace sg3d::cli {

int RunSynth(int argc, char** argv) {
  CLI::App app{
      "Write a synthetic building: a native scan (scan.json, mesh.ply, panoramas) and "
      "its ground truth gt.db. With --layout, also the same building in a dataset's own "
      "layout (docs/DATASETS.md): OUT/native holds the native scan, and the dataset folder "
      "sits beside it.",
      "sg3d synth"};
  std::string out, layout;
  SynthOptions o;
  app.add_option("--out", out, "output folder")->required();
  app.add_option("--layout", layout,
                 "also write it in this dataset layout: " +
                     DatasetFormatNames(DefaultDatasetFormats(), /*with_layout=*/true));
  AddSynthOptions(app, &o);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (layout.empty()) {
    PrintSynth(out, SynthesizeWithTruth(out, o));
    return 0;
  }
  const DatasetFormat& format = FindDatasetFormat(DefaultDatasetFormats(), layout, "--layout");
  if (!format.write_layout) Fail("--layout: ", layout, " is sg3d's own layout; leave --layout out");
  const std::string native = (std::filesystem::path(out) / "native").string();
  PrintSynth(native, SynthesizeWithTruth(native, o));
  const LayoutResult r = format.write_layout(native, out);
  std::printf("%s layout: %s (%zu panoramas, %zu objects, %zu rooms in its annotations)\n",
              format.name.c_str(), r.folder.c_str(), r.panoramas, r.objects, r.rooms);
  return 0;
}

int RunIngest(int argc, char** argv) {
  CLI::App app{
      "Read a scan folder (scan.json, docs/SCAN_FORMAT.md) into a database: building, "
      "cameras and mesh, in one transaction.",
      "sg3d ingest"};
  std::string db_path;
  IngestOptions o;
  app.add_option("SCAN", o.scan_dir, "scan folder holding scan.json, or a dataset's folder")
      ->required();
  app.add_option("--db", db_path, "database file (created if missing)")->required();
  AddSourceOptions(app, &o);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (o.source.work_dir.empty()) o.source.work_dir = DefaultWorkDir(db_path);
  o.Check();
  WithNewDatabase(db_path, [&](db::Database& db) {
    PrintIngest(db_path, RunStage(db, "ingest", &sg3d::RunIngest, o));
  });
  return 0;
}

int RunConvert(int argc, char** argv) {
  CLI::App app{
      "Write a dataset's folder, read as `sg3d ingest --format` reads it, as a native scan "
      "folder (docs/SCAN_FORMAT.md): scan.json with the panoramas where they are (absolute "
      "paths, or the reader's work folder), mesh.ply in sg3d's world frame, and the "
      "annotations as per-face label files truth_objects.txt and truth_rooms.txt (not used by "
      "a build: give them to `sg3d truth`).",
      "sg3d convert"};
  std::string out;
  IngestOptions o;
  app.add_option("SRC", o.scan_dir, "the dataset's folder")->required();
  app.add_option("--out", out, "the native scan folder to write (must not exist)")->required();
  AddSourceOptions(app, &o);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (o.source.work_dir.empty()) o.source.work_dir = out + "/sources";
  o.Check();
  const ConvertResult r = ConvertToNative(o.scan_dir, out, o.source);
  for (const std::string& note : r.notes) std::fprintf(stderr, "convert: %s\n", note.c_str());
  std::printf("converted %s (%s) to %s: %zu panoramas, %zu faces\n", o.scan_dir.c_str(),
              o.source.format.c_str(), out.c_str(), r.scan.panoramas.size(), r.faces);
  for (const std::string& f : r.label_files) {
    std::printf("  %s (per-face, from the annotations)\n", f.c_str());
  }
  return 0;
}

int RunTruth(int argc, char** argv) {
  CLI::App app{
      "Build a ground-truth database for a scan (docs/EVALUATION.md): the scan ingested (its "
      "rooms and categories from its room label file), objects from a per-face object label "
      "file (name, tab, COCO class; '-' for none) and each panorama's true instances cast from "
      "its pose. For a dataset (--format), objects and rooms come from the annotations it "
      "ships (docs/DATASETS.md). sg3d eval --gt takes it for any build of the same mesh.",
      "sg3d truth"};
  std::string db_path, objects;
  IngestOptions o;
  app.add_option("SCAN", o.scan_dir, "scan folder holding scan.json, or a dataset's folder")
      ->required();
  app.add_option("--db", db_path, "the ground-truth database to write (must not exist)")
      ->required();
  app.add_option("--objects", objects,
                 "per-face object label file (default for datasets: their annotations)");
  AddSourceOptions(app, &o);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (o.source.work_dir.empty()) o.source.work_dir = DefaultWorkDir(db_path);
  const TruthDatabaseResult r = WriteTruthDatabase(db_path, o, objects);
  PrintIngest(db_path, r.ingested);
  std::printf("truth: %zu objects, %zu rooms, %zu instances on %zu cameras, %zu structure faces\n",
              r.truth.objects, r.truth.rooms, r.truth.instances, r.truth.panoramas,
              r.truth.structure_faces);
  return 0;
}

int RunBuild(int argc, char** argv) {
  CLI::App app{
      "Run the pipeline on a scan into a database. Each stage commits on its own and is "
      "recorded in stage_run; --from/--until rerun part of it on an existing database, "
      "clearing what the later stages made from the old rows.",
      "sg3d build"};
  app.footer(StageList());
  std::string db_path;
  BuildOptions o;
  app.add_option("SCAN", o.ingest.scan_dir,
                 "scan folder, or a dataset's folder (needed when ingest runs)");
  app.add_option("--db", db_path, "database file")->required();
  AddSourceOptions(app, &o.ingest);
  AddBuildOptions(app, &o);
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (o.ingest.source.work_dir.empty()) o.ingest.source.work_dir = DefaultWorkDir(db_path);
  o.Check();
  const bool ingests = SelectedStages(o).first == 0;
  if (!ingests) {
    auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
    RunBuild(*db, o, [](const std::string& line) { std::printf("%s\n", line.c_str()); });
    return 0;
  }
  WithNewDatabase(db_path, [&](db::Database& db) {
    RunBuild(db, o, [](const std::string& line) { std::printf("%s\n", line.c_str()); });
  });
  return 0;
}

int RunFrames(int argc, char** argv) {
  CLI::App app{
      "Frames of a database's panoramas. `export` writes each frame as JPEG and an "
      "index.json (COCO images and categories) for a detector that runs elsewhere; "
      "bring its COCO results back with `sg3d build --from detect --detector "
      "import:FILE`.",
      "sg3d frames"};
  app.require_subcommand(1);
  CLI::App* exp = app.add_subcommand("export", "write the frames as JPEG files + index.json");
  std::string db_path, out;
  FrameExportOptions o;
  exp->add_option("DB", db_path, "database file")->required();
  exp->add_option("--out", out, "output folder")->required();
  exp->add_option("--quality", o.jpeg_quality, "JPEG quality")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  const size_t n = ExportFrames(*db, out, o);
  std::printf("exported %zu frames to %s (index.json lists them)\n", n, out.c_str());
  return 0;
}

int RunDetectImage(int argc, char** argv) {
  CLI::App app{
      "Run the real detector on images and print their detections (class, score, box in "
      "pixels x y w h). Several images run side by side, one per core, with progress on "
      "stderr.",
      "sg3d detect"};
  std::vector<std::string> images;
  std::string detector = "centernet", model_dir = DefaultCenterNetDir(), runtime = "xnnpack";
  int input = 512;
  double threshold = 0.3;
  bool json = false;
  app.add_option("IMAGE", images, "JPEG or PNG files")->required();
  app.add_option("--detector", detector, "centernet")->capture_default_str();
  app.add_option("--model-dir", model_dir, "CenterNet files (scripts/fetch-models)")
      ->capture_default_str();
  app.add_option("--centernet-runtime", runtime, "xnnpack or opencv")->capture_default_str();
  app.add_option("--centernet-input", input, "side of the square input (multiple of 32)")
      ->capture_default_str();
  app.add_option("--threshold", threshold, "lowest score shown")->capture_default_str();
  app.add_flag("--json", json,
               "print a JSON array (one image) or an object of arrays by file (several)");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (detector != "centernet") Fail("--detector: only centernet runs on plain images");
  const CenterNet net(model_dir, ParseCenterNetRuntime(runtime), input);  // checks `input`
  const std::vector<std::vector<Detection>> found = DetectImages(net, images, threshold);
  auto as_json = [](const std::vector<Detection>& dets) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& d : dets) {
      out.push_back({{"class", d.cls},
                     {"score", d.score},
                     {"bbox", {d.bbox_x, d.bbox_y, d.bbox_w, d.bbox_h}}});
    }
    return out;
  };
  if (json) {
    nlohmann::ordered_json out = nlohmann::ordered_json::object();
    for (size_t i = 0; i < images.size(); ++i) out[images[i]] = as_json(found[i]);
    std::printf("%s\n", (images.size() == 1 ? as_json(found[0]).dump(2) : out.dump(2)).c_str());
    return 0;
  }
  for (size_t i = 0; i < images.size(); ++i) {
    const std::string prefix = images.size() == 1 ? "" : images[i] + "  ";
    for (const auto& d : found[i]) {
      std::printf("%s%-14s %.3f  %7.1f %7.1f %7.1f %7.1f\n", prefix.c_str(), d.cls.c_str(), d.score,
                  d.bbox_x, d.bbox_y, d.bbox_w, d.bbox_h);
    }
  }
  return 0;
}

}  // namespace sg3d::cli
