#include "cli/commands.h"

#include <tbb/parallel_for.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/parse.h"
#include "datasets/datasets.h"
#include "datasets/ingest.h"
#include "db/database.h"
#include "db/edit.h"
#include "db/info.h"
#include "db/table_text.h"
#include "detect/centernet.h"
#include "detect/frame_export.h"
#include "eval/eval.h"
#include "eval/truth.h"
#include "export/export.h"
#include "framing/image_io.h"
#include "pipeline/build.h"
#include "pipeline/review.h"
#include "plot/check.h"
#include "plot/plot.h"
#include "query/extension.h"
#include "scan/mesh_io.h"
#include "sql/demo_sql.h"
#include "synth/synth.h"
#include "util/error.h"
#include "util/progress.h"

namespace sg3d::cli {
namespace {

void AddSynthOptions(CLI::App& app, SynthOptions* o) {
  app.add_option("--seed", o->seed, "random seed; the same seed gives the same building")
      ->capture_default_str();
  app.add_option("--floors", o->floors, "storeys")->capture_default_str();
  app.add_option("--rooms", o->rooms, "rooms per floor")->capture_default_str();
  app.add_option("--pano-width", o->pano_width, "panorama width in pixels (height is half)")
      ->capture_default_str();
  app.add_option("--pose-noise", o->pose_noise_m, "registration error: σ of position, m")
      ->capture_default_str();
  app.add_option("--pose-noise-deg", o->pose_noise_deg, "registration error: σ of rotation, °")
      ->capture_default_str();
  app.add_option("--vertex-noise", o->vertex_noise_m, "σ of mesh vertex noise, m")
      ->capture_default_str();
  app.add_option("--fragmentation", o->fragmentation, "probability a surface patch is detached")
      ->capture_default_str();
  app.add_option("--holes", o->hole_fraction, "fraction of mesh faces removed, in clusters")
      ->capture_default_str();
  app.add_option("--max-cameras-per-room", o->max_cameras_per_room)->capture_default_str();
  app.add_flag("!--no-mirror", o->mirror, "leave out the bathroom mirror");
  app.add_flag("!--no-picture", o->picture, "leave out the framed picture");
}

void PrintSynth(const std::string& dir, const SynthResult& r) {
  std::printf("synthesised %s: %zu floor(s), %zu rooms, %zu objects, %zu panoramas, %zu faces\n",
              dir.c_str(), r.floors, r.rooms, r.objects, r.panoramas, r.faces);
  std::printf("ground truth: %s\n", r.gt_db.c_str());
}

void PrintIngest(const std::string& db, const IngestResult& r) {
  std::printf("ingested into %s: %zu panoramas, %zu images, %zu vertices, %zu faces", db.c_str(),
              r.panoramas, r.images, r.vertices, r.faces);
  if (r.degenerate_faces) std::printf(" (%zu degenerate, kept)", r.degenerate_faces);
  std::printf("\n");
}

// Where a dataset reader keeps the files it makes (annotation labels, stitched panoramas, a
// mesh built from layouts): beside the database, named after it.
std::string DefaultWorkDir(const std::string& db_path) { return db_path + ".sources"; }

// --format and the reader's options, for ingest, build, truth and convert.
void AddSourceOptions(CLI::App& app, IngestOptions* o) {
  std::string formats;
  for (const DatasetFormat& f : DefaultDatasetFormats()) formats += "\n  " + f.name + ": " + f.summary;
  app.add_option("--format", o->source.format, "layout of SCAN (docs/DATASETS.md):" + formats)
      ->capture_default_str();
  app.add_option("--building", o->source.building,
                 "building name (default: the scan's, the model's, area's or house's)");
  app.add_option("--annotations", o->source.annotations,
                 "gibson: the 3D Scene Graph file (default: SCAN/3DSceneGraph_<model>.npz)");
  app.add_option("--work-dir", o->source.work_dir,
                 "where a dataset reader keeps what it makes (default: DB.sources)");
  app.add_option("--quaternion-tolerance", o->source.quaternion_tolerance,
                 "largest accepted | |q| - 1 | of a pose rotation")
      ->capture_default_str();
}

// The stages of the registry, one line each, for --help.
std::string StageList() {
  std::string out = "Stages, in order (db::StageScope: each one transaction, one stage_run row):";
  for (const StageEntry& s : DefaultStages().stages()) {
    out +=
        "\n  " + s.name + std::string(s.name.size() < 11 ? 11 - s.name.size() : 1, ' ') + s.summary;
  }
  return out;
}

void AddBuildOptions(CLI::App& app, BuildOptions* o) {
  app.add_option("--from", o->from, "first stage to run (" + DefaultStages().Names() + ")")
      ->default_str(DefaultStages().stages().front().name);
  app.add_option("--until", o->until, "last stage to run (default: all)");
  app.add_option("--frames", o->frame.frame_set,
                 "frame set: paper225, ring24, cube6 or yaw:pitch:fov[:size],... (default: "
                 "paper225, the paper's; ring24 with --detector centernet)");
  // The real detector's default frames: ring24 keeps paper225's AP at a tenth of its passes
  // (docs/BENCHMARKS.md); an explicit --frames always wins.
  app.parse_complete_callback([&app, o] {
    if (app.count("--frames") == 0 && o->detect.detector == "centernet") {
      o->frame.frame_set = "ring24";
    }
  });
  app.add_option("--detector", o->detect.detector,
                 "oracle (simulated from the scan's ground truth), import:FILE (COCO results), "
                 "centernet (real, CPU)")
      ->capture_default_str();
  app.add_option("--model-dir", o->detect.centernet.model_dir,
                 "CenterNet files (default: $SG3D_MODEL_DIR or ~/.cache/sg3d/centernet)");
  app.add_option("--centernet-runtime", o->detect.centernet.runtime,
                 "centernet: xnnpack (frames side by side, one core each) or opencv")
      ->capture_default_str();
  app.add_option("--centernet-input", o->detect.centernet.input,
                 "centernet: side of the square input in pixels (multiple of 32)")
      ->capture_default_str();
  app.add_option("--centernet-prior", o->detect.centernet.geometry_prior,
                 "centernet: drop boxes whose mesh surface cannot be their class (on/off)")
      ->capture_default_str();
  app.add_option("--threshold", o->detect.score_threshold, "keep detections with score >= this")
      ->capture_default_str();
  app.add_option("--oracle-seed", o->detect.oracle.seed, "seed of the simulated detector")
      ->capture_default_str();
  app.add_option("--oracle-truth", o->detect.oracle_truth,
                 "oracle: its ground-truth database (default: the scan's; needed for datasets)");
  app.add_option("--oracle-distractors", o->detect.oracle_distractors,
                 "oracle: its distractor surfaces (default: the scan's)");
  // The simulated detector's error terms (docs/ORACLE.md): raise them for a weaker detector.
  app.add_option("--oracle-miss", o->detect.oracle.miss_base,
                 "oracle: miss probability of a fully visible object")
      ->capture_default_str();
  app.add_option("--oracle-confusion", o->detect.oracle.confusion_base,
                 "oracle: mislabel probability of a fully visible object")
      ->capture_default_str();
  app.add_option("--oracle-boundary", o->detect.oracle.boundary_noise_px,
                 "oracle: masks dilated or eroded by up to this many frame pixels")
      ->capture_default_str();
  app.add_option("--oracle-spurious", o->detect.oracle.spurious_rate,
                 "oracle: random false detections per frame (Poisson mean)")
      ->capture_default_str();
  app.add_option("--weights", o->aggregate.aggregation.weighting,
                 "aggregation weights: distance (score / distance to the frame centre, the "
                 "paper) or score (the official code)")
      ->capture_default_str();
  app.add_option("--mvc", o->project.mvc.mode,
                 "multi-view consistency: full (weighted, two rounds: the paper) or none (per-face "
                 "majority: the pano-projection baseline)")
      ->capture_default_str();
  app.add_option("--refine-rounds", o->project.mvc.refine_rounds,
                 "pose refinement against the mesh before projection (--mvc full): rounds of "
                 "refine and re-label, 0 projects from the registered poses")
      ->capture_default_str();
  app.add_option("--room-cell", o->rooms.segment.cell, "room segmentation grid cell, m")
      ->capture_default_str();
  app.add_option("--passage-width", o->rooms.segment.passage_width,
                 "openings up to this width (doors) separate rooms, m")
      ->capture_default_str();
  app.add_option("--min-room-area", o->rooms.segment.min_room_area,
                 "smaller segmented rooms join the neighbour they share most with, m^2")
      ->capture_default_str();
  app.add_option("--voxel-size", o->attributes.voxel_size,
                 "edge of the building-wide voxel grid (voxel occupancy), m")
      ->capture_default_str();
}

}  // namespace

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
    PrintSynth(out, Synthesize(out, o));
    return 0;
  }
  const DatasetFormat& format = FindDatasetFormat(DefaultDatasetFormats(), layout, "--layout");
  if (!format.write_layout) Fail("--layout: ", layout, " is sg3d's own layout; leave --layout out");
  const std::string native = (std::filesystem::path(out) / "native").string();
  PrintSynth(native, Synthesize(native, o));
  const LayoutResult r = format.write_layout(native, out);
  std::printf("%s layout: %s (%zu panoramas, %zu objects, %zu rooms in its annotations)\n",
              r.format.c_str(), r.folder.c_str(), r.panoramas, r.objects, r.rooms);
  return 0;
}

// Opens (creating it and its folder if missing) the database a build starts in and runs `work`.
// If `work` fails and no stage ever finished in the database, a file this call created is
// removed again: a failed first ingest leaves nothing behind.
void WithNewDatabase(const std::string& db_path, const std::function<void(db::Database&)>& work) {
  const std::filesystem::path file(db_path);
  const bool existed = std::filesystem::exists(file);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  auto db = db::Database::Open(db_path, db::Database::Mode::kCreate);
  try {
    work(*db);
  } catch (...) {
    const bool empty = !existed && db::ReadInfo(*db).stages.empty();
    db.reset();
    if (empty) {
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    }
    throw;
  }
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

int RunExport(int argc, char** argv) {
  CLI::App app{
      "Export views of one or more buildings with their objects (visible and amodal masks, "
      "boxes, occlusion, truncation, rooms) and relationships, as COCO instances files (one per "
      "split), the scene-graph h5 files of the Scene-Graph-Benchmark lineage and one JSON per "
      "image, with the images as JPEG (docs/EXPORT.md).",
      "sg3d export"};
  std::vector<std::string> dbs;
  std::string out;
  ExportOptions o;
  app.add_option("DB", dbs, "databases (one dataset: unique image ids, one category list)")
      ->required();
  app.add_option("--out", out, "output folder (must be empty unless --force)")->required();
  app.add_option("--views", o.views,
                 "panoramas, frames:SET, sample:N[,fov=A-B][,pitch=A-B][,size=S|WxH][,seed=K], "
                 "cameras:FILE; several allowed")
      ->capture_default_str();
  std::string formats;
  for (const ExportFormat& f : DefaultExportFormats()) formats += "\n  " + f.name + ": " + f.summary;
  app.add_option("--format", o.formats, "file formats, several allowed (a,b or a b):" + formats)
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--source", o.source, "objects: automatic (and manual) or ground_truth")
      ->capture_default_str();
  app.add_flag("--accepted-only", o.accepted_only,
               "only objects a person accepted (sg3d serve --edit, or sg3d set ... review)");
  app.add_option("--min-score", o.min_score, "leave out objects scored below")
      ->capture_default_str();
  app.add_option("--min-visible-pixels", o.min_visible_pixels,
                 "leave an object out of a view where it shows fewer pixels")
      ->capture_default_str();
  app.add_option("--min-visible-fraction", o.min_visible_fraction, "or less of its amodal mask")
      ->capture_default_str();
  app.add_option("--classes", o.classes, "only these COCO classes");
  app.add_option("--split", o.split, "splits name=share,... summing to 1")->capture_default_str();
  app.add_option("--split-by", o.split_by, "kept whole in one split: room or building")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the split")->capture_default_str();
  app.add_option("--quality", o.jpeg_quality, "JPEG quality")->capture_default_str();
  app.add_flag("--force", o.force, "write into a non-empty folder");
  app.add_flag("--resume", o.resume,
               "continue an export into the same folder with the same options (needs json)");
  app.add_flag("--render", o.render,
               "cameras:FILE away from every panorama: render the mesh's own colours (marked "
               "\"rendered\": true)");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  const ExportResult r = Export(dbs, out, o);
  std::printf(
      "exported %zu views (%zu taken from the earlier run), %zu objects, %zu "
      "relationships to %s\n",
      r.views, r.resumed, r.objects, r.relationships, out.c_str());
  for (const auto& [split, n] : r.per_split)
    std::printf("  split %s: %zu views\n", split.c_str(), n);
  for (const auto& [p, n] : r.per_predicate) std::printf("  %-13s %zu\n", p.c_str(), n);
  if (std::find(o.formats.begin(), o.formats.end(), "sgg") != o.formats.end()) {
    std::printf("sgg: %s/sgg/ (num_val_im = %zu: its val images come first)\n", out.c_str(),
                r.sgg_num_val);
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
  o.annotated_rooms = o.source.format != "native";
  o.Check();
  if (objects.empty() && o.source.format == "native") {
    Fail("--objects: a native scan needs its per-face object label file");
  }
  if (std::filesystem::exists(db_path)) {
    Fail(db_path, ": exists; a ground truth is written whole into a new file");
  }
  try {
    auto db = db::Database::Open(db_path, db::Database::Mode::kCreate);
    const IngestResult ingested = RunStage(*db, "ingest", &sg3d::RunIngest, o);
    PrintIngest(db_path, ingested);
    if (objects.empty()) {
      if (ingested.truth_objects_file.empty()) {
        Fail(o.scan_dir, ": the ", o.source.format,
             " reader found no object annotations (give --objects FILE)");
      }
      objects = ingested.truth_objects_file;
    }
    const TruthResult t = BuildTruth(*db, objects, ingested.truth_classes);
    std::printf("truth: %zu objects, %zu rooms, %zu panorama instances on %zu panoramas\n",
                t.objects, t.rooms, t.instances, t.panoramas);
  } catch (...) {  // no half-made ground truth left behind
    for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    throw;
  }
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
  std::vector<std::vector<Detection>> found(images.size());
  Progress progress("detect", "images", images.size());
  tbb::parallel_for(size_t{0}, images.size(), [&](size_t i) {
    Image8 img;
    ReadColorImage(images[i], &img);
    found[i] = net.Detect(img, threshold);
    progress.Add();
  });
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
  app.add_flag("--json", json, "print one JSON object");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto gt = db::Database::Open(gt_path, db::Database::Mode::kReadOnly);
  auto pred = db::Database::Open(pred_path, db::Database::Mode::kReadOnly);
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

int RunSet(int argc, char** argv) {
  CLI::App app{
      "Set a node's attribute by hand: building name|function, room name|scene_category, "
      "object class|material|visual_texture|tactile_texture (checked against the "
      "vocabularies); with --attribute, any key of your own on any node. Column changes are "
      "recorded in manual_change.",
      "sg3d set"};
  std::string db_path;
  db::Edit e;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("NODE", e.node_type, "building, room, object (camera, floor with --attribute)")
      ->required();
  app.add_option("ID", e.id, "the node's id")->required();
  app.add_option("KEY", e.key, "the column (or, with --attribute, any key)")->required();
  app.add_option("VALUE", e.value, "the new value")->required();
  app.add_flag("--attribute", e.user_attribute, "store KEY = VALUE in the attribute table");
  e.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d set";
  app.add_option("--by", e.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  db::ApplyEdit(*db, e);
  std::printf("%s %lld: %s = %s\n", e.node_type.c_str(), static_cast<long long>(e.id),
              e.key.c_str(), e.value.c_str());
  return 0;
}

int RunMerge(int argc, char** argv) {
  CLI::App app{
      "Merge two objects or two rooms by hand: MERGED's faces, instances (objects) or objects "
      "and cameras (rooms) go to KEPT, and MERGED is deleted. The attributes and relations "
      "stages run again where they had run. Recorded as a manual change, undone by sg3d undo; "
      "a rerun of the project (rooms) stage makes the merge again on the new objects (rooms) "
      "that are the same things.",
      "sg3d merge"};
  std::string db_path;
  db::Merge m;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("NODE", m.node_type, "object or room")->required();
  app.add_option("KEPT", m.kept, "the id that stays")->required();
  app.add_option("MERGED", m.merged, "the id merged into it")->required();
  m.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d merge";
  app.add_option("--by", m.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const int64_t change = MergeNodes(
      *db, m, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  std::printf("%s %lld merged into %s %lld (change %lld)\n", m.node_type.c_str(),
              static_cast<long long>(m.merged), m.node_type.c_str(), static_cast<long long>(m.kept),
              static_cast<long long>(change));
  return 0;
}

// "3,7,10-12" → 3, 7, 10, 11, 12 (face ids; empty items are skipped); throws naming `flag` for
// anything else.
std::vector<int64_t> ParseFaceList(const std::string& text, const std::string& flag) {
  std::vector<int64_t> out;
  std::stringstream in(text);
  std::string token;
  while (std::getline(in, token, ',')) {
    if (token.empty()) continue;
    const size_t dash = token.find('-', 1);
    try {
      size_t used = 0;
      const int64_t a = std::stoll(token.substr(0, dash), &used);
      if (used != token.substr(0, dash).size() || a < 0) throw std::invalid_argument(token);
      int64_t b = a;
      if (dash != std::string::npos) {
        b = std::stoll(token.substr(dash + 1), &used);
        if (used != token.substr(dash + 1).size() || b < a) throw std::invalid_argument(token);
      }
      for (int64_t f = a; f <= b; ++f) out.push_back(f);
    } catch (const std::exception&) {
      Fail(flag, ": '", token, "' is not a face id or a range A-B of them");
    }
  }
  return out;
}

int RunSplit(int argc, char** argv) {
  CLI::App app{
      "Split faces off an object by hand: they become a new object (of --class, or the "
      "object's), with the object's instances split by the pixels that see them. The "
      "attributes and relations stages run again where they had run. Recorded as a manual "
      "change, undone by sg3d undo; a rerun of the project stage makes the split again.",
      "sg3d split"};
  std::string db_path, faces, faces_file;
  Split split;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("OBJECT", split.object, "the object's id")->required();
  app.add_option("--faces", faces, "face ids to split off: 3,7,10-12");
  app.add_option("--faces-file", faces_file, "a file of face ids (whitespace or commas)");
  app.add_option("--class", split.cls, "the new object's class (COCO; default: the object's)");
  split.changed_by = std::getenv("USER") ? std::getenv("USER") : "sg3d split";
  app.add_option("--by", split.changed_by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  split.faces = ParseFaceList(faces, "--faces");
  if (!faces_file.empty()) {
    std::ifstream in(faces_file);
    if (!in) Fail(faces_file, ": cannot read the face list");
    std::string list((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    std::replace_if(
        list.begin(), list.end(), [](char c) { return std::isspace(c); }, ',');
    for (int64_t f : ParseFaceList(list, faces_file)) split.faces.push_back(f);
  }
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const auto [change, made] = SplitObject(
      *db, split, [](const std::string& line) { std::fprintf(stderr, "%s\n", line.c_str()); });
  std::printf("%zu faces of object %lld split off as object %lld (change %lld)\n",
              split.faces.size(), static_cast<long long>(split.object),
              static_cast<long long>(made), static_cast<long long>(change));
  return 0;
}

int RunUndo(int argc, char** argv) {
  CLI::App app{
      "Undo a manual change (its id in manual_change, sg3d info or sg3d serve): a column "
      "takes back its value from before, a merge is undone; the undo is itself a change.",
      "sg3d undo"};
  std::string db_path;
  int64_t change = 0;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("CHANGE", change, "manual_change.id")->required();
  std::string by = std::getenv("USER") ? std::getenv("USER") : "sg3d undo";
  app.add_option("--by", by, "who makes the change")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kExisting);
  const auto [type, id] = UndoChange(*db, change, by + " (undo)", [](const std::string& line) {
    std::fprintf(stderr, "%s\n", line.c_str());
  });
  std::printf("change %lld undone (%s %lld)\n", static_cast<long long>(change), type.c_str(),
              static_cast<long long>(id));
  return 0;
}

int RunCheck(int argc, char** argv) {
  CLI::App app{
      "Check each panorama's registration against the mesh (docs/CHECK.md): the rotation that "
      "best aligns the mesh's depth and crease edges, cast from the pose, with the image's own "
      "edges, in degrees and pixels; cameras above --flag-deg are flagged. --out writes "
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
  app.add_flag("--refined", o.use_refined, "check the project stage's refined poses instead");
  app.add_flag("--json", json, "print the result as JSON");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  if (camera) o.camera = FindCamera(*db, *camera);
  const std::vector<CameraCheck> checks = CheckRegistration(*db, o);
  size_t flagged = 0;
  nlohmann::ordered_json j = nlohmann::ordered_json::array();
  for (const CameraCheck& c : checks) {
    flagged += c.flagged;
    j.push_back({{"camera_id", c.camera_id},
                 {"name", c.name},
                 {"edge_samples", c.edge_samples},
                 {"misalignment_deg", c.misalignment_deg},
                 {"misalignment_px", c.misalignment_px},
                 {"chamfer_px", c.chamfer_px},
                 {"chamfer_aligned_px", c.chamfer_aligned_px},
                 {"flagged", c.flagged},
                 {"overlay", c.overlay}});
  }
  if (json) {
    std::printf("%s\n", j.dump(2).c_str());
    return 0;
  }
  std::printf("%-16s %8s %10s %10s %12s\n", "camera", "samples", "misaligned", "(px)",
              "chamfer px");
  for (const CameraCheck& c : checks) {
    std::printf("%-16s %8zu %9.3f° %10.1f %5.2f → %4.2f%s\n", c.name.c_str(), c.edge_samples,
                c.misalignment_deg, c.misalignment_px, c.chamfer_px, c.chamfer_aligned_px,
                c.flagged ? "  FLAGGED" : "");
  }
  std::printf("%zu of %zu cameras flagged (misaligned by over %.2f deg)%s\n", flagged,
              checks.size(), o.flag_deg,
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
    PlotPanorama(*db, FindCamera(*db, *camera), out, stage);
  }
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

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
  PrintSynth(b.ingest.scan_dir, Synthesize(b.ingest.scan_dir, o));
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
