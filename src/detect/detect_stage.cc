#include "detect/detect_stage.h"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <tbb/parallel_for.h>

#include <nlohmann/json.hpp>

#include "db/stage_run.h"
#include "framing/frame_sampler.h"
#include "scan/scan.h"
#include "sql/detect_sql.h"
#include "util/error.h"
#include "util/time.h"

namespace sg3d {

void DetectOptions::Check() const {
  if (detector != "oracle") {
    Fail("--detector: unknown detector '", detector, "' (available here: oracle)");
  }
  if (!(score_threshold >= 0 && score_threshold <= 1)) {
    Fail("--threshold: must be in [0, 1], got ", score_threshold);
  }
  oracle.Check();
}

std::string DetectOptions::ToJson() const {
  nlohmann::json j{{"detector", detector}, {"score_threshold", score_threshold}};
  if (detector == "oracle") j["oracle"] = nlohmann::json::parse(oracle.ToJson());
  return j.dump();
}

namespace {

std::unique_ptr<Detector> MakeDetector(db::Database& db, const DetectOptions& o) {
  db::Statement s = db.Prepare(sql::kBuildingSource);
  if (!s.Step()) Fail(db.path(), ": no building (run ingest first)");
  const std::string dir = s.Text(0);
  const Scan scan = ReadScan(dir);
  if (!scan.ground_truth_db) {
    Fail(scan.json_path, ": ground_truth.database: the oracle detector (simulated) needs ground "
         "truth, and this scan has none");
  }
  return MakeOracleDetector(*scan.ground_truth_db, scan.ground_truth_distractors.value_or(""),
                            o.oracle);
}

void LoadImage(const std::string& path, int w, int h, Image8* out) {
  const cv::Mat img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty()) Fail(path, ": cannot read panorama image");
  if (img.cols != w || img.rows != h) {
    Fail(path, ": panorama is ", img.cols, "x", img.rows, ", the database says ", w, "x", h);
  }
  out->Resize(w, h, 3);
  cv::Mat dst(h, w, CV_8UC3, out->data.data());
  img.copyTo(dst);
}

}  // namespace

DetectResult RunDetect(db::Database& db, const DetectOptions& options) {
  options.Check();
  const std::string started = UtcNowIso8601();
  std::unique_ptr<Detector> detector = MakeDetector(db, options);

  struct Frame {
    int64_t id;
    std::string name;
    FrameSpec spec;
  };
  DetectResult result;
  db::Transaction txn(db);
  db.Exec(sql::kClearDetections);
  db::Statement insert = db.Prepare(sql::kInsertDetection);
  db::Statement frames_of = db.Prepare(sql::kSelectFrames);
  db::Statement panos = db.Prepare(sql::kSelectPanoramas);
  Image8 pano_image;
  while (panos.Step()) {
    PanoramaInfo pano{panos.Int(0), panos.Text(1), static_cast<int>(panos.Int(2)),
                      static_cast<int>(panos.Int(3))};
    std::vector<Frame> frames;
    frames_of.BindAll(pano.camera_id);
    while (frames_of.Step()) {
      frames.push_back({frames_of.Int(0), frames_of.Text(1),
                        {frames_of.Double(2), frames_of.Double(3), frames_of.Double(4),
                         static_cast<int>(frames_of.Int(5))}});
    }
    if (frames.empty()) continue;
    ++result.panoramas;
    std::vector<FrameSpec> specs;
    for (const Frame& f : frames) specs.push_back(f.spec);
    detector->BeginPanorama(pano, specs);
    std::unique_ptr<FrameSampler> sampler;
    if (detector->NeedsImage()) {
      LoadImage(panos.Text(4), pano.width, pano.height, &pano_image);
      sampler = std::make_unique<FrameSampler>(pano.width, pano.height);
      sampler->Prepare(specs);
      sampler->SetPanorama(pano_image);
    }
    std::vector<std::vector<Detection>> found(frames.size());
    tbb::parallel_for(size_t{0}, frames.size(), [&](size_t i) {
      Image8 image;
      FrameInput in{frames[i].name, frames[i].spec, nullptr};
      if (sampler) {
        sampler->SampleColor(frames[i].spec, &image);
        in.image = &image;
      }
      found[i] = detector->Detect(in);
    });
    for (size_t i = 0; i < frames.size(); ++i) {
      ++result.frames;
      for (const Detection& d : found[i]) {
        if (d.score < options.score_threshold) {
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
  const std::string simulated = options.detector == "oracle" ? " (simulated oracle)" : "";
  db::RecordStageRun(db, {"detect", options.ToJson(), started,
                          static_cast<int64_t>(result.detections),
                          std::to_string(result.detections) + " detections" + simulated + " on " +
                              std::to_string(result.frames) + " frames, " +
                              std::to_string(result.below_threshold) + " below threshold"});
  txn.Commit();
  return result;
}

}  // namespace sg3d
