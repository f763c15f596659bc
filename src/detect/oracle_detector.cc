#include "detect/oracle_detector.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/pose_columns.h"
#include "framing/frame_sampler.h"
#include "raycast/raycast_scene.h"
#include "sql/detect_sql.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/random.h"
#include "util/json_fields.h"

namespace sg3d {

void OracleOptions::Check() const {
  auto unit = [](double v) { return v >= 0 && v <= 1; };
  if (!unit(min_area_fraction) || !unit(miss_base) || !unit(miss_truncation) ||
      !unit(confusion_base) || !unit(confusion_truncation) || !unit(score_max) ||
      !unit(score_center_penalty) || !unit(score_truncation_penalty) || !unit(distractor_rate)) {
    Fail("oracle: probabilities, rates and score terms must be in [0, 1]");
  }
  if (score_noise < 0 || boundary_noise_px < 0 || boundary_noise_px > 20 || spurious_rate < 0 ||
      spurious_rate > 10) {
    Fail(
        "oracle: noise terms must be non-negative (boundary noise at most 20 px, spurious "
        "detections at most 10 per frame)");
  }
}

std::string OracleOptions::ToJson() const {
  return nlohmann::json{{"simulated", true},
                        {"seed", seed},
                        {"min_area_fraction", min_area_fraction},
                        {"miss_base", miss_base},
                        {"miss_truncation", miss_truncation},
                        {"confusion_base", confusion_base},
                        {"confusion_truncation", confusion_truncation},
                        {"score_max", score_max},
                        {"score_center_penalty", score_center_penalty},
                        {"score_truncation_penalty", score_truncation_penalty},
                        {"score_noise", score_noise},
                        {"boundary_noise_px", boundary_noise_px},
                        {"distractor_rate", distractor_rate},
                        {"spurious_rate", spurious_rate}}
      .dump();
}

OracleOptions OracleOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("oracle options", text);
  OracleOptions o;
  j.Get("seed", &o.seed);
  j.Get("min_area_fraction", &o.min_area_fraction);
  j.Get("miss_base", &o.miss_base);
  j.Get("miss_truncation", &o.miss_truncation);
  j.Get("confusion_base", &o.confusion_base);
  j.Get("confusion_truncation", &o.confusion_truncation);
  j.Get("score_max", &o.score_max);
  j.Get("score_center_penalty", &o.score_center_penalty);
  j.Get("score_truncation_penalty", &o.score_truncation_penalty);
  j.Get("score_noise", &o.score_noise);
  j.Get("boundary_noise_px", &o.boundary_noise_px);
  j.Get("distractor_rate", &o.distractor_rate);
  j.Get("spurious_rate", &o.spurious_rate);
  return o;
}

namespace {

// Classes a detector plausibly takes for one another (docs/FRAMING.md).
const std::map<std::string, std::vector<std::string>>& Confusions() {
  static const std::map<std::string, std::vector<std::string>> table = {
      {"chair", {"couch", "bench"}},
      {"couch", {"chair", "bed"}},
      {"bed", {"couch"}},
      {"oven", {"microwave", "refrigerator"}},
      {"microwave", {"oven", "tv"}},
      {"tv", {"laptop", "microwave"}},
      {"laptop", {"tv", "keyboard"}},
      {"dining table", {"bench", "bed"}},
      {"toilet", {"sink", "chair"}},
      {"sink", {"toilet"}},
      {"bottle", {"vase", "cup"}},
      {"vase", {"bottle", "potted plant"}},
      {"cup", {"bowl", "vase"}},
      {"bowl", {"cup"}},
      {"potted plant", {"vase"}},
      {"refrigerator", {"oven"}},
      {"book", {"laptop", "cell phone"}},
      {"clock", {"bowl"}},
      {"teddy bear", {"dog", "cat"}},
      {"suitcase", {"backpack", "handbag"}},
      {"bench", {"chair", "dining table"}},
      {"toaster", {"microwave"}},
  };
  return table;
}

const std::vector<std::string>& IndoorClasses() {
  static const std::vector<std::string> classes = {
      "chair",  "couch",     "potted plant", "bed",  "dining table", "toilet",   "tv",
      "laptop", "microwave", "oven",         "sink", "refrigerator", "book",     "clock",
      "vase",   "bottle",    "cup",          "bowl", "person",       "backpack", "handbag"};
  return classes;
}

struct LabelBox {
  size_t pixels = 0;
  int x0 = 1 << 30, y0 = 1 << 30, x1 = -1, y1 = -1;
  void Add(int x, int y) {
    ++pixels;
    x0 = std::min(x0, x);
    y0 = std::min(y0, y);
    x1 = std::max(x1, x);
    y1 = std::max(y1, y);
  }
};

// One sampled label, its pixels in the frame and what it stands for.
struct Target {
  std::string cls;
  bool distractor = false;
  std::vector<Eigen::Vector3f> samples;  // panorama-camera directions of a subset of its pixels
};

class OracleDetector : public Detector {
 public:
  OracleDetector(const std::string& gt_db, const std::string& distractors, OracleOptions o)
      : gt_path_(gt_db), options_(o) {
    options_.Check();
    gt_ = db::Database::Open(gt_db, db::Database::Mode::kReadOnly);
    if (!distractors.empty()) LoadDistractors(distractors);
  }

  std::string Name() const override { return "oracle"; }
  bool NeedsImage() const override { return false; }

  void BeginPanorama(const PanoramaInfo& pano, const std::vector<FrameSpec>& specs) override {
    pano_ = pano;
    db::Statement cam = gt_->Prepare(sql::kOracleCamera);
    cam.BindAll(pano.name);
    if (!cam.Step()) {
      Fail(gt_path_, ": camera '", pano.name, "' has no ground truth (oracle detector)");
    }
    if (cam.Int(1) != pano.width || cam.Int(2) != pano.height) {
      Fail(gt_path_, ": camera '", pano.name, "' is ", cam.Int(1), "x", cam.Int(2),
           " in the ground truth but ", pano.width, "x", pano.height, " in the scan");
    }
    const Pose truth = db::PoseColumns(cam, 3);
    const int64_t gt_camera = cam.Int(0);

    labels_.Resize(pano.width, pano.height, 1);
    std::fill(labels_.data.begin(), labels_.data.end(), 0u);
    targets_.clear();
    db::Statement inst = gt_->Prepare(sql::kOracleInstances);
    inst.BindAll(gt_camera);
    while (inst.Step()) {
      const Rle rle = RleFromString(inst.Text(1), pano.height, pano.width);
      targets_.push_back({inst.Text(2), false, {}});
      const uint32_t label = static_cast<uint32_t>(targets_.size());
      Paint(rle, label);
    }
    if (!distractor_faces_.empty()) PaintDistractors(truth);
    CollectSamples();
    sampler_ = std::make_unique<FrameSampler>(pano.width, pano.height);
    sampler_->Prepare(specs);
    sampler_->SetLabels(labels_);
  }

  std::vector<Detection> Detect(const FrameInput& frame) const override {
    const FrameSpec& spec = frame.spec;
    const int fw = spec.Width(), fh = spec.Height();
    LabelImage f;
    sampler_->SampleLabels(spec, &f);
    Fnv1a64 h;
    h.Update(pano_.name.data(), pano_.name.size());
    const std::string suffix = spec.Suffix();
    h.Update(suffix.data(), suffix.size());
    Random rng(options_.seed ^ h.Digest());

    // Area and bounding box of every label in the frame, in one pass.
    std::map<uint32_t, LabelBox> area;
    for (int y = 0; y < fh; ++y) {
      const uint32_t* row = &f.data[static_cast<size_t>(y) * fw];
      for (int x = 0; x < fw; ++x) {
        if (row[x]) area[row[x]].Add(x, y);
      }
    }
    std::vector<Detection> out;
    const Eigen::Matrix3f frame_from_pano = spec.PanoFromFrame().transpose().cast<float>();
    const PinholeModel model = spec.Model();
    const double frame_area = static_cast<double>(fw) * fh;
    for (const auto& [label, box] : area) {
      const Target& t = targets_[label - 1];
      if (box.pixels < options_.min_area_fraction * frame_area) continue;  // too small
      if (t.distractor) {
        if (!rng.Chance(options_.distractor_rate)) continue;
        Detection d;
        d.cls = t.cls;
        d.score = rng.Uniform(0.72, 0.95);
        if (MaskOf(f, label, box, &rng, &d)) out.push_back(d);
        continue;
      }
      const double tau = Truncation(t, frame_from_pano, model, fw, fh);
      if (rng.Chance(options_.miss_base + options_.miss_truncation * tau)) continue;
      Detection d;
      d.cls = t.cls;
      if (rng.Chance(options_.confusion_base + options_.confusion_truncation * tau)) {
        d.cls = Confuse(t.cls, &rng);
      }
      if (!MaskOf(f, label, box, &rng, &d)) continue;
      const double cx = d.bbox_x + d.bbox_w / 2 - fw / 2.0, cy = d.bbox_y + d.bbox_h / 2 - fh / 2.0;
      const double r = std::hypot(cx, cy) / (std::hypot(fw, fh) / 2.0);
      d.score =
          std::clamp(options_.score_max - options_.score_center_penalty * r -
                         options_.score_truncation_penalty * tau + rng.Normal(options_.score_noise),
                     0.0, 1.0);
      out.push_back(d);
    }
    // Random false detections: an ellipse of a random indoor class.
    const double poisson_l = std::exp(-options_.spurious_rate);
    double p = rng.Uniform();
    while (p > poisson_l) {
      Detection d;
      d.cls = IndoorClasses()[rng.Int(0, static_cast<int>(IndoorClasses().size()) - 1)];
      d.score = rng.Uniform(0.55, 0.9);
      const int w = rng.Int(fw / 10, fw / 3), hh = rng.Int(fh / 10, fh / 3);
      const int x = rng.Int(0, fw - w), y = rng.Int(0, fh - hh);
      cv::Mat m = cv::Mat::zeros(fh, fw, CV_8U);
      cv::ellipse(m, cv::Point(x + w / 2, y + hh / 2), cv::Size(w / 2, hh / 2), 0, 0, 360,
                  cv::Scalar(1), cv::FILLED);
      d.mask = EncodeMask(m.data, fh, fw);
      d.bbox_x = x;
      d.bbox_y = y;
      d.bbox_w = w;
      d.bbox_h = hh;
      out.push_back(d);
      p *= rng.Uniform();
    }
    return out;
  }

 private:
  void Paint(const Rle& rle, uint32_t label) {
    SG3D_CHECK(rle.width == labels_.width && rle.height == labels_.height && labels_.channels == 1,
               "ground-truth mask of another size");
    PaintMask(rle, label, labels_.data.data());
  }

  void LoadDistractors(const std::string& path) {
    std::ifstream in(path);
    if (!in) Fail(path, ": cannot open distractors file");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in, json_fields::DepthLimit(path));
    } catch (const nlohmann::json::exception& e) {
      Fail(path, ": not valid JSON: ", e.what());
    }
    if (!j.contains("distractors") || !j["distractors"].is_array()) {
      Fail(path, ": distractors: expected an array");
    }
    for (const auto& d : j["distractors"]) {
      std::string cls;
      if (d.contains("looks_like") && d["looks_like"].is_string()) {
        cls = d["looks_like"].get<std::string>();
      } else {
        // A mirror shows its room: it is taken for one of the room's objects.
        db::Statement s = gt_->Prepare(sql::kOracleRoomClasses);
        s.BindAll(d.value("room", std::string()));
        std::vector<std::string> classes;
        while (s.Step()) classes.push_back(s.Text(0));
        cls = classes.empty() ? "sink" : classes[distractor_classes_.size() % classes.size()];
      }
      distractor_classes_.push_back(cls);
      for (const auto& f : d.value("faces", nlohmann::json::array())) {
        distractor_faces_[f.get<uint32_t>()] = static_cast<uint32_t>(distractor_classes_.size());
      }
    }
    mesh_scene_ = std::make_unique<RaycastScene>(db::ReadMesh(*gt_));
  }

  // Distractor pixels: the first hit from the true pose is a mirror or picture face.
  void PaintDistractors(const Pose& truth) {
    std::vector<RayHit> hits(labels_.data.size());
    mesh_scene_->FirstHitsImage(truth, pano_.Model(), hits.data());
    const uint32_t base = static_cast<uint32_t>(targets_.size());
    for (const std::string& cls : distractor_classes_) targets_.push_back({cls, true, {}});
    for (size_t i = 0; i < hits.size(); ++i) {
      if (hits[i].face == kInvalidFace || labels_.data[i] != 0) continue;
      auto it = distractor_faces_.find(hits[i].face);
      if (it != distractor_faces_.end()) labels_.data[i] = base + it->second;
    }
  }

  // Directions of every third pixel in each direction of each object, for truncation.
  void CollectSamples() {
    const CameraModel m = pano_.Model();
    for (int y = 1; y < labels_.height; y += 3) {
      for (int x = 1; x < labels_.width; x += 3) {
        const uint32_t l = labels_.at(x, y);
        if (l) targets_[l - 1].samples.push_back(m.PixelToRay(x + 0.5, y + 0.5).cast<float>());
      }
    }
  }

  // Fraction of the object that the frame cuts off: its samples inside the frame against those
  // inside a frame twice as wide with the same focal length.
  double Truncation(const Target& t, const Eigen::Matrix3f& frame_from_pano,
                    const PinholeModel& model, int fw, int fh) const {
    size_t inside = 0, wide = 0;
    const bool lens = model.distortion().Any();
    const float fx = static_cast<float>(model.fx()), cx = static_cast<float>(model.cx());
    const float fy = static_cast<float>(model.fy()), cy = static_cast<float>(model.cy());
    for (const Eigen::Vector3f& d : t.samples) {
      const Eigen::Vector3f q = frame_from_pano * d;
      if (q.z() <= 0) continue;
      float x = fx * q.x() / q.z() + cx, y = fy * q.y() / q.z() + cy;
      if (lens) {
        Eigen::Vector2d p;
        model.Project(q.cast<double>(), &p);
        x = static_cast<float>(p.x());
        y = static_cast<float>(p.y());
      }
      if (x >= -0.5f * fw && x < 1.5f * fw && y >= -0.5f * fh && y < 1.5f * fh) {
        ++wide;
        if (x >= 0 && x < fw && y >= 0 && y < fh) ++inside;
      }
    }
    return wide == 0 ? 0.0 : 1.0 - static_cast<double>(inside) / wide;
  }

  std::string Confuse(const std::string& cls, Random* rng) const {
    auto it = Confusions().find(cls);
    if (it != Confusions().end() && rng->Chance(0.85)) {
      return it->second[rng->Int(0, static_cast<int>(it->second.size()) - 1)];
    }
    std::string other;
    do other = IndoorClasses()[rng->Int(0, static_cast<int>(IndoorClasses().size()) - 1)];
    while (other == cls);
    return other;
  }

  // The label's mask with noisy boundaries; false if nothing is left. Works on the label's box
  // grown by the noise radius, so its cost follows the object's size, not the frame's.
  bool MaskOf(const LabelImage& f, uint32_t label, const LabelBox& box, Random* rng,
              Detection* d) const {
    const int fw = f.width, fh = f.height;
    const int k = rng->Int(0, options_.boundary_noise_px);
    const int x0 = std::max(0, box.x0 - k), y0 = std::max(0, box.y0 - k);
    const int x1 = std::min(fw - 1, box.x1 + k), y1 = std::min(fh - 1, box.y1 + k);
    cv::Mat m(y1 - y0 + 1, x1 - x0 + 1, CV_8U);
    for (int y = y0; y <= y1; ++y) {
      uint8_t* dst = m.ptr<uint8_t>(y - y0);
      const uint32_t* src = &f.data[static_cast<size_t>(y) * fw];
      for (int x = x0; x <= x1; ++x) dst[x - x0] = src[x] == label ? 1 : 0;
    }
    if (k > 0) {
      const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * k + 1, 2 * k + 1});
      if (rng->Chance(0.5)) {
        cv::dilate(m, m, kernel, {-1, -1}, 1, cv::BORDER_CONSTANT, cv::Scalar(0));
      } else {
        cv::erode(m, m, kernel);
      }
    }
    const cv::Rect r = cv::boundingRect(m);
    if (r.area() == 0) return false;
    d->mask = EncodeMaskRoi(m.data, x0, y0, m.cols, m.rows, fh, fw);
    d->bbox_x = x0 + r.x;
    d->bbox_y = y0 + r.y;
    d->bbox_w = r.width;
    d->bbox_h = r.height;
    return true;
  }

  std::string gt_path_;
  OracleOptions options_;
  std::unique_ptr<db::Database> gt_;
  std::map<uint32_t, uint32_t> distractor_faces_;  // gt mesh face → 1-based distractor
  std::vector<std::string> distractor_classes_;
  std::unique_ptr<RaycastScene> mesh_scene_;
  PanoramaInfo pano_;
  LabelImage labels_;
  std::vector<Target> targets_;  // label − 1 → target
  std::unique_ptr<FrameSampler> sampler_;
};

}  // namespace

std::unique_ptr<Detector> MakeOracleDetector(const std::string& gt_db,
                                             const std::string& distractors,
                                             const OracleOptions& options) {
  return std::make_unique<OracleDetector>(gt_db, distractors, options);
}

}  // namespace sg3d
