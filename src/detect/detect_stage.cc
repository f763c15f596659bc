#include "detect/detect_stage.h"

#include <tbb/parallel_for.h>

#include <filesystem>
#include <future>
#include <nlohmann/json.hpp>

#include "db/mesh_store.h"
#include "db/readers.h"
#include "detect/centernet.h"
#include "detect/import_detector.h"
#include "framing/frame_sampler.h"
#include "framing/frame_stage.h"
#include "framing/image_io.h"
#include "scan/scan.h"
#include "sql/detect_sql.h"
#include "util/error.h"
#include "util/progress.h"
#include "util/json_fields.h"

namespace sg3d {

void DetectOptions::Check() const {
  if (detector != "oracle" && detector != "centernet" && detector.rfind("import:", 0) != 0) {
    Fail("--detector: unknown detector '", detector,
         "' (available: oracle, import:FILE, centernet)");
  }
  if (detector == "import:") Fail("--detector: import: needs a file, as import:FILE");
  // Prerequisites are checked before any stage of a build runs, so a missing model or file
  // does not leave a half-run pipeline behind.
  if (detector.rfind("import:", 0) == 0 && !std::filesystem::exists(detector.substr(7))) {
    Fail(detector.substr(7), ": detections file not found (--detector import:FILE)");
  }
  if (detector == "centernet") {
    CheckCenterNetInput(ParseCenterNetRuntime(centernet.runtime), centernet.input);
    const std::string dir =
        centernet.model_dir.empty() ? DefaultCenterNetDir() : centernet.model_dir;
    for (const char* f : {"centernet.json", "centernet.bin", "labels.ts"}) {
      if (!std::filesystem::exists(dir + "/" + f)) {
        Fail(dir, "/", f,
             ": CenterNet model file missing (run scripts/fetch-models, or set "
             "SG3D_MODEL_DIR)");
      }
    }
  }
  if (score_threshold && !(*score_threshold >= 0 && *score_threshold <= 1)) {
    Fail("--threshold: must be in [0, 1], got ", *score_threshold);
  }
  oracle.Check();
  for (const std::string* f : {&oracle_truth, &oracle_distractors}) {
    if (!f->empty() && !std::filesystem::exists(*f)) {
      Fail(f == &oracle_truth ? "--oracle-truth" : "--oracle-distractors", ": ", *f, ": not found");
    }
  }
}

double DefaultScoreThreshold(const std::string& detector) {
  return detector == "centernet" ? 0.3 : 0.7;
}

double DetectOptions::Threshold() const {
  return score_threshold ? *score_threshold : DefaultScoreThreshold(detector);
}

std::string DetectOptions::ToJson() const {
  // The threshold in force, so that a rerun from these options keeps it.
  nlohmann::json j{{"detector", detector}, {"score_threshold", Threshold()}};
  if (detector == "oracle") {
    j["oracle"] = nlohmann::json::parse(oracle.ToJson());
    if (!oracle_truth.empty()) j["oracle"]["truth"] = oracle_truth;
    if (!oracle_distractors.empty()) j["oracle"]["distractors"] = oracle_distractors;
  }
  if (detector == "centernet") {
    j["centernet"] = {{"model", "@vladmandic/human@3.3.6 models/centernet (MB3-CenterNet)"},
                      {"runtime", centernet.runtime},
                      {"input", centernet.input},
                      {"decode_threshold", centernet.decode_threshold},
                      {"mask", "dominant mesh depth layer in the box, GrabCut fallback"},
                      {"bin_fraction", centernet.bin_fraction},
                      {"min_half_depth_m", centernet.min_half_depth_m},
                      {"depth_extent", centernet.depth_extent},
                      {"geometry_prior", centernet.geometry_prior}};
  }
  return j.dump();
}

DetectOptions DetectOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("detect options", text);
  DetectOptions o;
  j.Get("detector", &o.detector);
  if (j.Has("score_threshold")) {
    double t = 0;
    j.Get("score_threshold", &t);
    o.score_threshold = t;
  }
  if (j.Has("oracle")) {
    const json_fields::OptionsJson oracle = j.Sub("oracle");
    o.oracle = OracleOptions::FromJson(oracle.Text());
    oracle.Get("truth", &o.oracle_truth);
    oracle.Get("distractors", &o.oracle_distractors);
  }
  const json_fields::OptionsJson c = j.Sub("centernet");  // the model is the one fetched
  c.Get("runtime", &o.centernet.runtime);
  c.Get("input", &o.centernet.input);
  c.Get("decode_threshold", &o.centernet.decode_threshold);
  c.Get("bin_fraction", &o.centernet.bin_fraction);
  c.Get("min_half_depth_m", &o.centernet.min_half_depth_m);
  c.Get("depth_extent", &o.centernet.depth_extent);
  c.Get("geometry_prior", &o.centernet.geometry_prior);
  return o;
}

namespace {

std::unique_ptr<Detector> MakeDetector(db::Database& db, const DetectOptions& o) {
  if (o.detector == "centernet") return MakeCenterNetDetector(o.centernet, db::ReadMesh(db));
  if (o.detector.rfind("import:", 0) == 0) {
    std::map<int64_t, ImportFrame> frames;
    db::Statement f = db.Prepare(sql::kAllFrames);
    while (f.Step()) {
      frames[f.Int(0)] = {f.Text(1), static_cast<int>(f.Int(2)), static_cast<int>(f.Int(3))};
    }
    std::map<int, std::string> classes;
    db::Statement c = db.Prepare(sql::kAllClasses);
    while (c.Step()) classes[static_cast<int>(c.Int(0))] = c.Text(1);
    return MakeImportDetector(o.detector.substr(7), frames, classes);
  }
  if (!o.oracle_truth.empty()) {
    return MakeOracleDetector(o.oracle_truth, o.oracle_distractors, o.oracle);
  }
  const db::BuildingRow building = db::ReadBuilding(db);
  const std::string &dir = building.source_path, &format = building.source_format;
  if (format != "native") {
    Fail(db.path(), ": the oracle detector (simulated) needs an sg3d ground truth, and a ", format,
         " dataset has none of its own: pass --oracle-truth GT.db (from `sg3d truth "
         "--format ",
         format, "`) or choose --detector centernet");
  }
  const Scan scan = ReadScan(dir);
  if (!scan.ground_truth_db) {
    Fail(scan.json_path,
         ": ground_truth.database: the oracle detector (simulated) needs ground "
         "truth, and this scan has none");
  }
  return MakeOracleDetector(*scan.ground_truth_db,
                            o.oracle_distractors.empty()
                                ? scan.ground_truth_distractors.value_or("")
                                : o.oracle_distractors,
                            o.oracle);
}

}  // namespace

DetectResult RunDetect(db::StageScope& scope, const DetectOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  std::unique_ptr<Detector> detector = MakeDetector(db, options);

  DetectResult result;
  const double threshold = options.Threshold();
  scope.ClearOutputs();
  db::Statement insert = db.Prepare(sql::kInsertDetection);
  FrameReader frame_reader(db);
  Image8 pano_image;
  db::Statement count = db.Prepare(sql::kDetectFrameCount);
  count.Step();
  Progress progress("detect", "frames", static_cast<size_t>(count.Int(0)));
  // The cameras (panoramas and pinhole images) that have frames, with their frames.
  std::vector<db::PanoramaRow> panoramas;
  std::vector<std::vector<FrameRow>> frames_of;
  for (db::PanoramaRow& pano : db::ReadCameraImages(db)) {
    std::vector<FrameRow> frames = frame_reader.Of(pano);
    if (frames.empty()) continue;
    panoramas.push_back(std::move(pano));
    frames_of.push_back(std::move(frames));
  }
  // One sampler while the panorama size stays: its maps (per pitch, FoV and size) are made once.
  std::unique_ptr<FrameSampler> sampler;
  std::pair<int, int> sampler_size;
  // The next panorama's image is decoded on a thread of its own while this one's frames run,
  // so no core waits for the JPEG decoder between panoramas.
  std::future<Image8> next_image;
  auto decode = [&](size_t k) {
    return std::async(std::launch::async, [&panoramas, k] {
      Image8 image;
      ReadPanoramaImage(panoramas[k], &image);
      return image;
    });
  };
  if (detector->NeedsImage() && !panoramas.empty()) next_image = decode(0);
  for (size_t p = 0; p < panoramas.size(); ++p) {
    const db::PanoramaRow& pano = panoramas[p];
    if (detector->NeedsImage()) {
      pano_image = next_image.get();  // rethrows a decoding error naming the file
      if (p + 1 < panoramas.size()) next_image = decode(p + 1);
    }
    const std::vector<FrameRow>& frames = frames_of[p];
    ++result.panoramas;
    std::vector<FrameSpec> specs;
    for (const FrameRow& f : frames) specs.push_back(f.spec);
    detector->BeginPanorama(pano, specs);
    if (detector->NeedsImage()) {
      if (!sampler || sampler_size != std::make_pair(pano.width, pano.height)) {
        sampler = std::make_unique<FrameSampler>(pano.width, pano.height);
        sampler_size = {pano.width, pano.height};
      }
      sampler->Prepare(specs);
      sampler->SetPanorama(pano_image);
    }
    std::vector<std::vector<Detection>> found(frames.size());
    tbb::parallel_for(size_t{0}, frames.size(), [&](size_t i) {
      Image8 image;
      FrameInput in{frames[i].name, frames[i].spec, nullptr};
      if (detector->NeedsImage()) {
        sampler->SampleColor(frames[i].spec, &image);
        in.image = &image;
      }
      found[i] = detector->Detect(in);
      progress.Add();
    });
    for (size_t i = 0; i < frames.size(); ++i) {
      ++result.frames;
      for (const Detection& d : found[i]) {
        if (d.score < threshold) {
          ++result.below_threshold;
          continue;
        }
        std::optional<std::string> rle;
        if (d.mask) rle = RleToString(*d.mask);
        insert.Run(frames[i].id, detector->Name(), d.cls, d.score, d.bbox_x, d.bbox_y, d.bbox_w,
                   d.bbox_h, rle);
        ++result.detections;
      }
    }
  }
  if (result.frames == 0) Fail(db.path(), ": no frames to detect on (run the frame stage first)");
  const std::string simulated =
      options.detector == "oracle" ? " (simulated oracle)" : " (" + options.detector + ")";
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.detections),
               std::to_string(result.detections) + " detections" + simulated + " on " +
                   std::to_string(result.frames) + " frames, " +
                   std::to_string(result.below_threshold) + " below threshold " +
                   nlohmann::json(threshold).dump() +
                   (detector->Summary().empty() ? "" : ", " + detector->Summary()));
  return result;
}

}  // namespace sg3d
