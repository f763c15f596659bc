// The amodal datasets' layouts (docs/EXPORT.md, kins/ and cocoa/), with the images in
// OUT/images:
//  - kins: KINS-2020's annotation file per split (<split>.json: images, annotations,
//    categories), each annotation with `a_segm` / `i_segm` (the amodal and visible masks as COCO
//    polygon lists, the largest first: several loaders decode only the first), `a_bbox`,
//    `i_bbox`, `a_area`, `i_area` and `ico_id`, its depth order in the view (1 nearest), as
//    the KINS loaders of AIStron, BCNet and the amodal mmdetection forks read them through
//    pycocotools' frPyObjects;
//  - cocoa: COCO-Amodal's (the amodalAPI's `Amodal` class): one annotation per image with its
//    `regions` in depth order, each with `segmentation` (one polygon, the amodal mask's
//    largest part), `area`, `order`, `occlude_rate`, `name`, `isStuff` (0 for the objects, 1
//    for the structure's classes behind them) and, for an occluded region, `visible_mask` and
//    `invisible_mask` (compressed RLE), and `depth_constraint` ("i-j,...": region i occludes
//    region j, by order).
// A view's depth order comes from its "in front of" / "behind" relationships: an object's order
// is one more than the number of objects in front of it, ties by object id.
#include <algorithm>
#include <filesystem>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "export/writer.h"
#include "util/file_whole.h"
#include "util/rle.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;

// Contours are traced on the mask enlarged `scale` times (nearest), so that the polygon runs
// 1 / (2 scale) px inside the boundary pixels' outer edges rather than through their centres:
// rasterised by pycocotools, the polygons give the masks back with IoU 0.999 (median on a demo
// export of 320 px views, the worst 0.92; through the centres 0.95, and far less on small
// objects). Half a pixel matters less the larger the mask: 4 up to 256 px, 2 up to 512, then 1
// (a wall's mask enlarged 4 times took 11 ms a view).
int ScaleFor(int w, int h) {
  const int side = std::max(w, h);
  return side <= 256 ? 4 : side <= 512 ? 2 : 1;
}

Rle ParseRle(const ExportJson& segmentation) {
  return RleFromString(segmentation["counts"].get<std::string>(),
                       segmentation["size"][0].get<int>(), segmentation["size"][1].get<int>());
}

// The mask's outer contours as COCO polygons [x0, y0, x1, y1, ...] in pixel coordinates (a
// pixel's centre at +0.5), the largest (by enclosed area) first; holes are filled (a COCO
// polygon list is a union). Empty for an empty mask.
ExportJson Polygons(const Rle& rle) {
  ExportJson out = ExportJson::array();
  if (rle.Area() == 0) return out;
  int x, y, w, h;
  rle.BoundingBox(&x, &y, &w, &h);
  std::vector<uint8_t> pixels = DecodeMask(rle);
  const cv::Mat mask(rle.height, rle.width, CV_8U, pixels.data());
  // The box with a pixel of margin, so that contours close inside it.
  cv::Mat roi = cv::Mat::zeros(h + 2, w + 2, CV_8U);
  mask(cv::Rect(x, y, w, h)).copyTo(roi(cv::Rect(1, 1, w, h)));
  const int scale = ScaleFor(w, h);
  cv::Mat big;
  cv::resize(roi, big, cv::Size(), scale, scale, cv::INTER_NEAREST);
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(big, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
  std::vector<std::pair<double, size_t>> by_area;
  for (size_t k = 0; k < contours.size(); ++k) {
    if (contours[k].size() >= 3) by_area.emplace_back(-cv::contourArea(contours[k]), k);
  }
  std::sort(by_area.begin(), by_area.end());
  for (const auto& [area, k] : by_area) {
    ExportJson poly = ExportJson::array();
    for (const cv::Point& p : contours[k]) {
      poly.push_back(x - 1 + (p.x + 0.5) / scale);
      poly.push_back(y - 1 + (p.y + 0.5) / scale);
    }
    out.push_back(std::move(poly));
  }
  return out;
}

// An occluded region's masks: `visible` (COCO RLE JSON) as its visible_mask and the amodal
// pixels that are not visible as its invisible_mask; returns those hidden pixels.
std::vector<uint8_t> Occluded(const Rle& amodal, const ExportJson& visible, ExportJson* region) {
  std::vector<uint8_t> hidden = DecodeMask(amodal);
  const std::vector<uint8_t> seen = DecodeMask(ParseRle(visible));
  for (size_t p = 0; p < hidden.size(); ++p) hidden[p] = hidden[p] && !seen[p];
  (*region)["visible_mask"] = visible;
  (*region)["invisible_mask"] = {
      {"size", visible["size"]},
      {"counts", RleToString(EncodeMask(hidden.data(), amodal.height, amodal.width))}};
  return hidden;
}

// Depth order per annotation index (1 nearest), from the view's front / behind relationships.
std::vector<int> DepthOrder(const ExportView& view) {
  std::map<int64_t, size_t> index;
  for (const ExportJson& a : *view.objects) index[a["object_id"].get<int64_t>()] = index.size();
  std::vector<int> in_front(index.size(), 0);
  for (const ExportJson& r : *view.relationships) {
    const size_t s = index.at(r["subject"].get<int64_t>()),
                 o = index.at(r["object"].get<int64_t>());
    if (r["predicate"] == "in front of") ++in_front[o];
    if (r["predicate"] == "behind") ++in_front[s];
  }
  std::vector<size_t> rank(index.size());
  for (size_t k = 0; k < rank.size(); ++k) rank[k] = k;
  std::stable_sort(rank.begin(), rank.end(),
                   [&](size_t a, size_t b) { return in_front[a] < in_front[b]; });
  std::vector<int> order(index.size());
  for (size_t k = 0; k < rank.size(); ++k) order[rank[k]] = static_cast<int>(k) + 1;
  return order;
}

// One COCO-like file per split: images, annotations (one record per the writer's unit) and
// categories.
class AmodalWriter : public ExportWriter {
 public:
  explicit AmodalWriter(const char* folder) : folder_(folder) {}
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    fs::create_directories(begin.out / folder_);
    images_ = std::make_unique<Spools>(begin.spool, folder_ + "_images");
    annotations_ = std::make_unique<Spools>(begin.spool, folder_ + "_annotations");
  }
  void View(const ExportView& view) override {
    (*images_)[view.split].Add(*view.image);
    Annotate(view, DepthOrder(view), (*annotations_)[view.split]);
  }
  void End(ExportResult* result) override {
    for (const std::string& split : begin_->splits) {
      if (!images_->has(split)) continue;
      WriteFileWhole((begin_->out / folder_ / (split + ".json")).string(), [&](std::ostream& o) {
        WriteCocoHead(o, &(*images_)[split], &(*annotations_)[split], begin_->categories);
        o << "}\n";
      });
    }
    result->notes.push_back(folder_ + ": " + (begin_->out / folder_).string() + "/<split>.json, " +
                            Note());
  }

 protected:
  virtual void Annotate(const ExportView& view, const std::vector<int>& order, Spool& out) = 0;
  virtual std::string Note() const = 0;

 private:
  std::string folder_;
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spools> images_, annotations_;
};

class KinsWriter : public AmodalWriter {
 public:
  KinsWriter() : AmodalWriter("kins") {}

 protected:
  void Annotate(const ExportView& view, const std::vector<int>& order, Spool& out) override {
    for (size_t k = 0; k < view.objects->size(); ++k) {
      const ExportJson& a = (*view.objects)[k];
      out.Add({{"id", a["id"]},
               {"image_id", a["image_id"]},
               {"category_id", a["category_id"]},
               {"iscrowd", 0},
               {"a_segm", Polygons(ParseRle(a["amodal_segmentation"]))},
               {"i_segm", Polygons(ParseRle(a["segmentation"]))},
               {"a_bbox", a["amodal_bbox"]},
               {"i_bbox", a["bbox"]},
               {"a_area", a["amodal_area"]},
               {"i_area", a["area"]},
               {"ico_id", order[k]},
               {"object_id", a["object_id"]},
               {"occluded_fraction", a["occluded_fraction"]}});
    }
  }
  std::string Note() const override {
    return "KINS-2020's keys (a_segm / i_segm polygons, a_bbox, i_bbox, a_area, i_area, ico_id)";
  }
};

class CocoaWriter : public AmodalWriter {
 public:
  CocoaWriter() : AmodalWriter("cocoa") {}

 protected:
  void Annotate(const ExportView& view, const std::vector<int>& order, Spool& out) override {
    std::vector<size_t> by_order(view.objects->size());
    for (size_t k = 0; k < by_order.size(); ++k) by_order[order[k] - 1] = k;
    ExportJson regions = ExportJson::array();
    std::map<int64_t, int> order_of;  // object id → its region's order
    for (size_t k : by_order) {
      const ExportJson& a = (*view.objects)[k];
      order_of[a["object_id"].get<int64_t>()] = order[k];
      const Rle amodal = ParseRle(a["amodal_segmentation"]);
      ExportJson polygons = Polygons(amodal);
      ExportJson region = {{"segmentation", polygons.empty() ? ExportJson::array() : polygons[0]},
                           {"area", a["amodal_area"]},
                           {"order", order[k]},
                           {"occlude_rate", a["occluded_fraction"]},
                           {"name", a["class"]},
                           {"isStuff", 0},
                           {"category_id", a["category_id"]},
                           {"object_id", a["object_id"]}};
      if (a["area"].get<int64_t>() < a["amodal_area"].get<int64_t>()) {
        Occluded(amodal, a["segmentation"], &region);
      }
      regions.push_back(std::move(region));
    }
    std::string constraints;
    auto constrain = [&](int front, int back) {
      constraints += (constraints.empty() ? "" : ",") + std::to_string(front) + "-" +
                     std::to_string(back);
    };
    for (const ExportJson& r : *view.relationships) {
      if (r["predicate"] != "occludes") continue;
      constrain(order_of.at(r["subject"].get<int64_t>()), order_of.at(r["object"].get<int64_t>()));
    }
    // The structure behind them (isStuff 1): each class's amodal mask, after every object in
    // depth order (objects stand in front of the walls and floor they hide), occluded by the
    // objects whose visible pixels cover part of it.
    std::vector<int> seen_order;  // per pixel, the order of the object seen there (0: none)
    if (!view.stuff->empty()) {
      for (size_t k : by_order) {
        const std::vector<uint8_t> m = DecodeMask(ParseRle((*view.objects)[k]["segmentation"]));
        seen_order.resize(m.size(), 0);
        for (size_t p = 0; p < m.size(); ++p) {
          if (m[p]) seen_order[p] = order[k];
        }
      }
    }
    int next_order = static_cast<int>(by_order.size());
    for (const ExportJson& st : *view.stuff) {
      const Rle amodal = ParseRle(st["amodal_segmentation"]);
      const int64_t amodal_area = st["amodal_area"].get<int64_t>();
      ExportJson polygons = Polygons(amodal);
      ExportJson region = {
          {"segmentation", polygons.empty() ? ExportJson::array() : polygons[0]},
          {"area", amodal_area},
          {"order", ++next_order},
          {"occlude_rate",
           amodal_area > 0 ? 1.0 - static_cast<double>(st["area"].get<int64_t>()) / amodal_area
                           : 0.0},
          {"name", st["class"]},
          {"isStuff", 1}};
      if (st["area"].get<int64_t>() < amodal_area) {
        const std::vector<uint8_t> hidden = Occluded(amodal, st["segmentation"], &region);
        std::set<int> in_front;
        for (size_t p = 0; p < seen_order.size(); ++p) {
          if (hidden[p] && seen_order[p]) in_front.insert(seen_order[p]);
        }
        for (int k : in_front) constrain(k, next_order);
      }
      regions.push_back(std::move(region));
    }
    out.Add({{"id", (*view.image)["id"]},
             {"image_id", (*view.image)["id"]},
             {"regions", std::move(regions)},
             {"depth_constraint", constraints},
             {"size", next_order}});
  }
  std::string Note() const override {
    return "COCO-Amodal's regions (one annotation per image, regions in depth order, the "
           "structure's stuff after the objects)";
  }
};

}  // namespace

std::unique_ptr<ExportWriter> MakeKinsWriter() { return std::make_unique<KinsWriter>(); }
std::unique_ptr<ExportWriter> MakeCocoaWriter() { return std::make_unique<CocoaWriter>(); }

}  // namespace sg3d
