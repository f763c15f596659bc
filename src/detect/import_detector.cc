#include "detect/import_detector.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <set>

#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {
namespace {

using Json = nlohmann::json;

class ImportDetector : public Detector {
 public:
  ImportDetector(const std::string& path, const std::map<int64_t, ImportFrame>& frames,
                 const std::map<int, std::string>& classes)
      : name_("import:" + path) {
    std::ifstream in(path);
    if (!in) Fail(path, ": cannot open detections file");
    Json root;
    try {
      root = Json::parse(in, json_fields::DepthLimit(path));
    } catch (const Json::exception& e) {
      Fail(path, ": not valid JSON: ", e.what());
    }
    if (!root.is_array()) Fail(path, ": expected a JSON array of COCO results");
    std::map<std::string, const ImportFrame*> by_file;
    std::set<std::string> class_names;
    for (const auto& [id, f] : frames) {
      by_file[f.name + ".jpg"] = &f;
      by_file[f.name] = &f;
    }
    for (const auto& [id, name] : classes) class_names.insert(name);
    for (size_t i = 0; i < root.size(); ++i) {
      const Json& e = root[i];
      const std::string where = path + ": [" + std::to_string(i) + "]";
      if (!e.is_object()) Fail(where, ": expected an object");
      const ImportFrame* frame = nullptr;
      if (e.contains("image_id")) {
        if (!e["image_id"].is_number_integer()) Fail(where, ".image_id: expected an integer");
        auto it = frames.find(e["image_id"].get<int64_t>());
        if (it == frames.end()) {
          Fail(where, ".image_id: no frame with id ", e["image_id"].get<int64_t>(),
               " (ids are those of index.json from `sg3d frames export`)");
        }
        frame = &it->second;
      } else if (e.contains("file_name")) {
        if (!e["file_name"].is_string()) Fail(where, ".file_name: expected a string");
        auto it = by_file.find(e["file_name"].get<std::string>());
        if (it == by_file.end()) {
          Fail(where, ".file_name: unknown frame '", e["file_name"].get<std::string>(), "'");
        }
        frame = it->second;
      } else {
        Fail(where, ": needs image_id or file_name");
      }
      Detection d;
      if (e.contains("category_name")) {
        if (!e["category_name"].is_string()) Fail(where, ".category_name: expected a string");
        d.cls = e["category_name"].get<std::string>();
        if (!class_names.count(d.cls))
          Fail(where, ".category_name: '", d.cls, "' is no COCO class");
      } else if (e.contains("category_id") && e["category_id"].is_number_integer()) {
        auto it = classes.find(e["category_id"].get<int>());
        if (it == classes.end()) {
          Fail(where, ".category_id: ", e["category_id"].get<int>(), " is no COCO category id");
        }
        d.cls = it->second;
      } else {
        Fail(where, ": needs category_id (integer) or category_name");
      }
      if (!e.contains("score") || !e["score"].is_number()) Fail(where, ".score: expected a number");
      d.score = e["score"].get<double>();
      if (!(d.score >= 0 && d.score <= 1)) Fail(where, ".score: expected a value in [0, 1]");
      const int fw = frame->width, fh = frame->height;
      if (!e.contains("bbox") || !e["bbox"].is_array() || e["bbox"].size() != 4) {
        Fail(where, ".bbox: expected [x, y, w, h]");
      }
      for (const auto& v : e["bbox"]) {
        if (!v.is_number()) Fail(where, ".bbox: expected four numbers");
      }
      d.bbox_x = e["bbox"][0].get<double>();
      d.bbox_y = e["bbox"][1].get<double>();
      d.bbox_w = e["bbox"][2].get<double>();
      d.bbox_h = e["bbox"][3].get<double>();
      if (d.bbox_w <= 0 || d.bbox_h <= 0 || d.bbox_x < -1 || d.bbox_y < -1 ||
          d.bbox_x + d.bbox_w > fw + 1 || d.bbox_y + d.bbox_h > fh + 1) {
        Fail(where, ".bbox: [", d.bbox_x, ", ", d.bbox_y, ", ", d.bbox_w, ", ", d.bbox_h,
             "] is not inside the ", fw, "x", fh, " frame");
      }
      if (e.contains("segmentation") && !e["segmentation"].is_null()) {
        d.mask = ParseMask(e["segmentation"], fw, fh, where + ".segmentation");
      }
      by_frame_[frame->name].push_back(std::move(d));
    }
  }

  std::string Name() const override { return name_; }
  bool NeedsImage() const override { return false; }
  void BeginPanorama(const PanoramaInfo&, const std::vector<FrameSpec>&) override {}
  std::vector<Detection> Detect(const FrameInput& frame) const override {
    auto it = by_frame_.find(frame.frame_name);
    return it == by_frame_.end() ? std::vector<Detection>{} : it->second;
  }

 private:
  static Rle ParseMask(const Json& seg, int fw, int fh, const std::string& where) {
    const int64_t n = int64_t{fw} * fh;
    if (seg.is_object()) {
      if (!seg.contains("size") || !seg["size"].is_array() || seg["size"].size() != 2 ||
          !seg["size"][0].is_number_integer() || !seg["size"][1].is_number_integer()) {
        Fail(where, ".size: expected [height, width]");
      }
      // Compared as 64-bit values: [4294968096, 800] read as int was 800 × 800.
      const int64_t h = seg["size"][0].get<int64_t>(), w = seg["size"][1].get<int64_t>();
      if (h != fh || w != fw) {
        Fail(where, ".size: [", h, ", ", w, "] but the frame is ", fw, "x", fh);
      }
      if (!seg.contains("counts")) Fail(where, ".counts: missing");
      const Json& c = seg["counts"];
      try {
        if (c.is_string()) return RleFromString(c.get<std::string>(), fh, fw);
        if (c.is_array()) {
          Rle rle{fh, fw, {}};
          uint64_t total = 0;
          for (const auto& v : c) {
            // One run is at most the frame; a larger one (4294967306 read as uint32 was 10) is
            // refused before it can wrap.
            if (!v.is_number_integer() || v.get<int64_t>() < 0 || v.get<int64_t>() > n) {
              Fail("counts must be integers in [0, ", n, "], got ", v.dump());
            }
            rle.counts.push_back(static_cast<uint32_t>(v.get<int64_t>()));
            total += rle.counts.back();
          }
          if (total != static_cast<uint64_t>(n)) {
            Fail("counts sum to ", total, ", expected ", n);
          }
          return rle;
        }
      } catch (const Error& e) {
        Fail(where, ".counts: ", e.what());
      }
      Fail(where, ".counts: expected an RLE string or a list of run lengths");
    }
    if (seg.is_array()) {
      cv::Mat m = cv::Mat::zeros(fh, fw, CV_8U);
      std::vector<std::vector<cv::Point>> polys;
      for (const auto& poly : seg) {
        if (!poly.is_array() || poly.size() < 6 || poly.size() % 2) {
          Fail(where, ": a polygon needs at least 3 points as [x0, y0, x1, y1, ...]");
        }
        std::vector<cv::Point> pts;
        for (size_t k = 0; k < poly.size(); k += 2) {
          if (!poly[k].is_number() || !poly[k + 1].is_number()) {
            Fail(where, ": polygon coordinates must be numbers");
          }
          // Within a frame's width of the frame: ±1e300 became a full-frame mask after 7 s.
          const double x = poly[k].get<double>(), y = poly[k + 1].get<double>();
          if (!(std::abs(x) <= 2.0 * fw && std::abs(y) <= 2.0 * fh)) {
            Fail(where, ": polygon point (", x, ", ", y, ") is far outside the ", fw, "x", fh,
                 " frame");
          }
          pts.emplace_back(cvRound(poly[k].get<double>()), cvRound(poly[k + 1].get<double>()));
        }
        polys.push_back(pts);
      }
      cv::fillPoly(m, polys, cv::Scalar(1));
      return EncodeMask(m.data, fh, fw);
    }
    Fail(where, ": expected an RLE object or a list of polygons");
  }

  std::string name_;
  std::map<std::string, std::vector<Detection>> by_frame_;
};

}  // namespace

std::unique_ptr<Detector> MakeImportDetector(const std::string& path,
                                             const std::map<int64_t, ImportFrame>& frames,
                                             const std::map<int, std::string>& classes) {
  return std::make_unique<ImportDetector>(path, frames, classes);
}

}  // namespace sg3d
