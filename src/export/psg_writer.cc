// OpenPSG's panoptic scene graph layout (docs/EXPORT.md, psg/), as its PanopticSceneGraphDataset
// reads it (openpsg/datasets/psg.py, pipelines/loading.py): one psg.json
//   {"data": [{file_name, height, width, image_id, pan_seg_file_name, segments_info,
//              annotations, relations, coco_image_id}],
//    "thing_classes", "stuff_classes", "predicate_classes", "test_image_ids"}
// and one panoptic PNG per view, whose pixel (R, G, B) is the segment R + 256 G + 256² B
// (panopticapi's rgb2id; 0: void). segments_info[i] and annotations[i] describe segment i:
// category_id is 0-based over thing_classes then stuff_classes, an annotation's bbox is
// [x0, y0, x1, y1] (bbox_mode 0); a relation is [subject, object, predicate], the first two
// indices into the image's segments, the predicate 0-based into predicate_classes (the loader
// adds 1). Things are the view's objects (their visible masks); stuff is the structure the
// view sees (face_structure: wall, floor, ceiling, door, window), which no scene-graph dataset
// of real buildings has. The class lists are PSG's own 80 + 53, so that category ids mean what
// they mean to a model trained on PSG; the predicates are the export's.
#include <algorithm>
#include <array>
#include <filesystem>
#include <map>
#include <set>

#include "export/writer.h"
#include "framing/image_io.h"
#include "plot/plot.h"
#include "util/error.h"
#include "util/file_whole.h"
#include "util/rle.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;

// PSG's stuff classes (COCO panoptic's 53), in its order: category ids 80..132.
// clang-format off
const char* const kPsgStuff[] = {
    "banner", "blanket", "bridge", "cardboard", "counter", "curtain", "door-stuff", "floor-wood",
    "flower", "fruit", "gravel", "house", "light", "mirror-stuff", "net", "pillow", "platform",
    "playingfield", "railroad", "river", "road", "roof", "sand", "sea", "shelf", "snow",
    "stairs", "tent", "towel", "wall-brick", "wall-stone", "wall-tile", "wall-wood",
    "water-other", "window-blind", "window-other", "tree-merged", "fence-merged",
    "ceiling-merged", "sky-other-merged", "cabinet-merged", "table-merged", "floor-other-merged",
    "pavement-merged", "mountain-merged", "grass-merged", "dirt-merged", "paper-merged",
    "food-other-merged", "building-other-merged", "rock-merged", "wall-other-merged",
    "rug-merged"};
// clang-format on
constexpr int kPsgThings = 80;
static_assert(std::size(kPsgStuff) == 53);

// The PSG stuff class of each structure class: the merged "other" classes where PSG splits by
// material (sg3d does not know a wall's).
int StuffCategory(const std::string& structure) {
  static const std::map<std::string, std::string> kOf = {{"wall", "wall-other-merged"},
                                                         {"floor", "floor-other-merged"},
                                                         {"ceiling", "ceiling-merged"},
                                                         {"door", "door-stuff"},
                                                         {"window", "window-other"}};
  const std::string& name = kOf.at(structure);
  const auto* end = std::end(kPsgStuff);
  return kPsgThings + static_cast<int>(std::find(std::begin(kPsgStuff), end, name) -
                                       std::begin(kPsgStuff));
}

// A segment's id, as R + 256 G + 256² B: a thing's colour is its object's on the floor plans
// and in sg3d serve (plot::InstanceRgb), a stuff class's a fixed one; never 0 (void) and unique
// in the image (a colour taken moves to the next id).
uint32_t SegmentId(std::array<int, 3> rgb, std::set<uint32_t>* used) {
  uint32_t id = static_cast<uint32_t>(rgb[0]) | static_cast<uint32_t>(rgb[1]) << 8 |
                static_cast<uint32_t>(rgb[2]) << 16;
  while (id == 0 || used->count(id)) id = (id + 1) & 0xffffff;
  used->insert(id);
  return id;
}

std::array<int, 3> StuffRgb(const std::string& structure) {
  static const std::map<std::string, std::array<int, 3>> kRgb = {{"wall", {190, 190, 215}},
                                                                 {"floor", {150, 120, 90}},
                                                                 {"ceiling", {235, 235, 225}},
                                                                 {"door", {120, 80, 40}},
                                                                 {"window", {140, 200, 240}}};
  return kRgb.at(structure);
}

ExportJson XyxyBox(const ExportJson& xywh) {
  const double x = xywh[0].get<double>(), y = xywh[1].get<double>();
  return {x, y, x + xywh[2].get<double>(), y + xywh[3].get<double>()};
}

class PsgWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    fs::create_directories(begin.out / "psg" / "panoptic");
    data_ = std::make_unique<Spool>(begin.spool / "psg_data.jsonl");
    things_ = ExportJson::array();
    for (const ExportJson& c : begin.categories) things_.push_back(c["name"]);
    SG3D_CHECK(things_.size() == kPsgThings, "the class table has ", things_.size(),
               " classes, PSG's thing classes are 80");
  }

  void View(const ExportView& view) override {
    const ExportJson& image = *view.image;
    const int width = image["width"].get<int>(), height = image["height"].get<int>();
    const std::string id = std::to_string(image["id"].get<int64_t>());
    std::vector<uint32_t> pixels(static_cast<size_t>(width) * height, 0);
    std::set<uint32_t> used;
    ExportJson segments = ExportJson::array(), annotations = ExportJson::array();
    std::map<int64_t, int> index_of;  // object id → its segment's index
    auto add = [&](const ExportJson& region, int category, bool thing) {
      const uint32_t segment =
          SegmentId(thing ? InstanceRgb(region["object_id"].get<int64_t>())
                          : StuffRgb(region["class"].get<std::string>()),
                    &used);
      PaintMask(RleFromString(region["segmentation"]["counts"].get<std::string>(), height, width),
                segment, pixels.data());
      ExportJson info = {{"id", segment},
                         {"category_id", category},
                         {"iscrowd", 0},
                         {"isthing", thing ? 1 : 0},
                         {"area", region["area"]}};
      if (thing) info["object_id"] = region["object_id"];
      segments.push_back(std::move(info));
      annotations.push_back(
          {{"bbox", XyxyBox(region["bbox"])}, {"bbox_mode", 0}, {"category_id", category}});
    };
    for (size_t k = 0; k < view.objects->size(); ++k) {
      const ExportJson& a = (*view.objects)[k];
      index_of[a["object_id"].get<int64_t>()] = static_cast<int>(segments.size());
      add(a, view.labels[k] - 1, true);
    }
    for (const ExportJson& s : *view.stuff) {
      add(s, StuffCategory(s["class"].get<std::string>()), false);
      ++stuff_;
    }
    ExportJson relations = ExportJson::array();
    for (const ExportJson& r : *view.relationships) {
      relations.push_back({index_of.at(r["subject"].get<int64_t>()),
                           index_of.at(r["object"].get<int64_t>()), PredicateIndex(r["predicate"])});
    }
    if (relations.empty()) ++without_relations_;
    const std::string png = "psg/panoptic/" + view.file + ".png";
    Image8 out;
    out.Resize(width, height, 3);  // BGR, as WriteColorImage writes it: the file is R, G, B
    for (size_t p = 0; p < pixels.size(); ++p) {
      out.data[3 * p + 0] = static_cast<uint8_t>(pixels[p] >> 16);
      out.data[3 * p + 1] = static_cast<uint8_t>(pixels[p] >> 8);
      out.data[3 * p + 2] = static_cast<uint8_t>(pixels[p]);
    }
    const fs::path path = begin_->out / png, part = path.string() + ".part.png";
    WriteColorImage(out, part.string());
    fs::rename(part, path);
    data_->Add({{"file_name", "images/" + view.file + ".jpg"},
                {"height", height},
                {"width", width},
                {"image_id", id},
                {"pan_seg_file_name", png},
                {"segments_info", segments},
                {"annotations", annotations},
                {"relations", relations},
                {"coco_image_id", id}});
    if (view.split != "train") test_ids_.push_back(id);
    if (view.split == "val") val_ids_.push_back(id);
  }

  void End(ExportResult* result) override {
    ExportJson stuff = ExportJson::array(), predicates = ExportJson::array();
    for (const char* s : kPsgStuff) stuff.push_back(s);
    for (const std::string& p : ExportPredicates()) predicates.push_back(p);
    WriteFileWhole((begin_->out / "psg" / "psg.json").string(), [&](std::ostream& o) {
      o << "{\"data\":[";
      data_->CopyAsArray(o);
      o << "],\"thing_classes\":" << things_.dump() << ",\"stuff_classes\":" << stuff.dump()
        << ",\"predicate_classes\":" << predicates.dump()
        << ",\"test_image_ids\":" << ExportJson(test_ids_).dump()
        << ",\"val_image_ids\":" << ExportJson(val_ids_).dump() << "}\n";
    });
    std::string note = "psg: " + (begin_->out / "psg" / "psg.json").string() +
                       " for OpenPSG (ann_file; img_prefix and seg_prefix " +
                       begin_->out.string() + "): its loader knows train and test only, so "
                       "test_image_ids holds the val and the test views (" +
                       std::to_string(test_ids_.size()) + "), val_image_ids the val ones; " +
                       std::to_string(stuff_) + " stuff segments (walls, floors, ceilings)";
    if (stuff_ == 0) {
      note += " — none: the databases have no face_structure rows (rerun the project stage, "
              "sg3d build --from project)";
    }
    if (without_relations_ > 0) {
      note += "; the loader drops the " + std::to_string(without_relations_) +
              " views without relations";
    }
    result->notes.push_back(note);
  }

 private:
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spool> data_;
  ExportJson things_;
  std::vector<std::string> test_ids_, val_ids_;
  size_t stuff_ = 0, without_relations_ = 0;
};

}  // namespace

std::unique_ptr<ExportWriter> MakePsgWriter() { return std::make_unique<PsgWriter>(); }

}  // namespace sg3d
