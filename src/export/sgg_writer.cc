// The scene-graph files of the Scene-Graph-Benchmark lineage (docs/EXPORT.md, sgg/):
// VG-SGG-with-attri.h5, VG-SGG-dicts-with-attri.json and image_data.json, with the images
// linked as VG_100K/<id>.jpg. libhdf5 only here.
#include <hdf5.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <sstream>

#include "export/writer.h"
#include "util/error.h"
#include "util/file_whole.h"

namespace sg3d {

namespace fs = std::filesystem;
using Json = ExportJson;

namespace {

// A view as the scene-graph files hold it: boxes (x, y, w, h px) with 1-based labels and
// attributes, relationships between its boxes with 1-based predicates.
struct SggImage {
  int64_t id = 0;
  int width = 0, height = 0;
  std::string split, file;
  std::vector<std::array<int, 4>> boxes;
  std::vector<int> labels, attributes;
  std::vector<std::array<int, 3>> relationships;  // subject box, object box, predicate

  // From a view's labels: a box per annotation, a relationship per relationship.
  static SggImage FromView(const ExportView& v) {
    SggImage im;
    std::map<int64_t, int> box_of;  // object id → its box
    for (size_t k = 0; k < v.objects->size(); ++k) {
      const Json& a = (*v.objects)[k];
      const auto& b = a["bbox"];
      box_of[a["object_id"].get<int64_t>()] = static_cast<int>(im.boxes.size());
      im.boxes.push_back({b[0].get<int>(), b[1].get<int>(), b[2].get<int>(), b[3].get<int>()});
      im.labels.push_back(v.labels[k]);
      im.attributes.push_back(v.attributes[k]);
    }
    for (const Json& r : *v.relationships) {
      const int id = PredicateIndex(r["predicate"]) + 1;
      im.relationships.push_back(
          {box_of.at(r["subject"].get<int64_t>()), box_of.at(r["object"].get<int64_t>()), id});
    }
    const Json& image = *v.image;
    im.id = image["id"], im.width = image["width"], im.height = image["height"];
    im.split = v.split;
    im.file = v.file + ".jpg";
    return im;
  }
  Json ToJson() const {
    return {{"id", id},
            {"width", width},
            {"height", height},
            {"split", split},
            {"file", file},
            {"boxes", boxes},
            {"labels", labels},
            {"attributes", attributes},
            {"relationships", relationships}};
  }
  static SggImage FromJson(const Json& j) {
    SggImage im;
    im.id = j["id"], im.width = j["width"], im.height = j["height"];
    im.split = j["split"], im.file = j["file"];
    im.boxes = j["boxes"].get<std::vector<std::array<int, 4>>>();
    im.labels = j["labels"].get<std::vector<int>>();
    im.attributes = j["attributes"].get<std::vector<int>>();
    im.relationships = j["relationships"].get<std::vector<std::array<int, 3>>>();
    return im;
  }
};

// How the rows fall into the loader's splits.
struct SggSplits {
  size_t num_val_im = 0;         // val rows with boxes and relationships, first, flag 0
  size_t val_unread = 0;         // val rows without, flag 1
  size_t train_non_overlap = 0;  // train rows filter_non_overlap drops
};

// One int32 dataset of `rows` × `cols` (a vector when cols is 0) of an HDF5 file, written
// front to back a block of rows at a time.
class Column {
 public:
  Column(hid_t file, const char* name, size_t rows, size_t cols, std::string path)
      : name_(name), cols_(cols), path_(std::move(path)) {
    hsize_t dims[2] = {rows, cols};
    const hid_t space = H5Screate_simple(cols ? 2 : 1, dims, nullptr);
    set_ = H5Dcreate2(file, name, H5T_STD_I32LE, space, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT);
    H5Sclose(space);
    if (set_ < 0) Fail(path_, ": cannot create the dataset '", name_, "'");
  }
  Column(const Column&) = delete;
  ~Column() { H5Dclose(set_); }
  void Add(int32_t value) {
    buffer_.push_back(value);
    if (buffer_.size() >= (1u << 16) && buffer_.size() % std::max<size_t>(cols_, 1) == 0) Flush();
  }
  void Flush() {
    const size_t width = std::max<size_t>(cols_, 1), rows = buffer_.size() / width;
    if (rows == 0) return;
    hsize_t start[2] = {written_, 0}, count[2] = {rows, cols_};
    const hid_t file_space = H5Dget_space(set_);
    const hid_t memory_space = H5Screate_simple(cols_ ? 2 : 1, count, nullptr);
    herr_t rc = H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    if (rc >= 0) {
      rc = H5Dwrite(set_, H5T_NATIVE_INT32, memory_space, file_space, H5P_DEFAULT, buffer_.data());
    }
    H5Sclose(memory_space);
    H5Sclose(file_space);
    if (rc < 0) Fail(path_, ": cannot write the dataset '", name_, "' (disk full?)");
    written_ += rows;
    buffer_.clear();
  }

 private:
  hid_t set_ = -1;
  std::string name_;
  size_t cols_;
  std::string path_;
  std::vector<int32_t> buffer_;
  hsize_t written_ = 0;
};

// Does any relationship of `im` join two boxes that overlap as maskrcnn's boxlist_iou sees
// them (at the 1024 scale, with its one-pixel slop)? load_graphs drops train images where none
// does (filter_non_overlap, its default for train).
bool AnyRelatedBoxesOverlap(const SggImage& im) {
  const double f = 1024.0 / std::max(im.width, im.height);
  auto box = [&](int k) {
    const auto& [x, y, w, h] = im.boxes[k];
    const double cx = std::lround((x + 0.5 * w) * f), cy = std::lround((y + 0.5 * h) * f);
    const double bw = std::max<long>(1, std::lround(w * f)), bh = std::max<long>(1, std::lround(h * f));
    return std::array<double, 4>{cx - bw / 2, cy - bh / 2, cx + bw / 2, cy + bh / 2};
  };
  for (const auto& [s, o, p] : im.relationships) {
    const auto a = box(s), b = box(o);
    const double w = std::min(a[2], b[2]) - std::max(a[0], b[0]) + 1;
    const double h = std::min(a[3], b[3]) - std::max(a[1], b[1]) + 1;
    if (w > 0 && h > 0) return true;
  }
  return false;
}

// Scene-Graph-Benchmark's load_graphs reads the rows flagged 0 (train and val) or 2 (test),
// drops those without boxes and, by default (filter_empty_rels), without relationships, and
// takes val as the first num_val_im of what is left. So that its val is exactly the val views
// under either filter_empty_rels setting, the rows go: val views with boxes and relationships
// (flag 0, num_val_im of them), train (0), test (2), and last the val views without boxes or
// relationships, flagged 1, which no split of the loader reads (with filter_empty_rels=False
// they would otherwise slide into train).
void WriteSgg(Spools& spools, size_t boxes, size_t nrel, const fs::path& dir,
              const Json& categories, const std::vector<std::string>& attributes,
              SggSplits* counts) {
  auto usable = [](const SggImage& im) { return !im.boxes.empty() && !im.relationships.empty(); };
  // (split, which val rows): 1 = the usable ones, 2 = the rest, 0 = every row.
  const std::vector<std::pair<std::string, int>> order = {
      {"val", 1}, {"train", 0}, {"test", 0}, {"val", 2}};
  auto for_each_image = [&](auto&& f) {
    for (const auto& [split, part] : order) {
      if (!spools.has(split)) continue;
      spools[split].ForEach([&](const Json& j) {
        const SggImage im = SggImage::FromJson(j);
        if (part == 0 || (part == 1) == usable(im)) f(im, part == 2);
      });
    }
  };
  size_t n = 0;
  for (const std::string split : {"val", "train", "test"}) n += spools.has(split) ? spools[split].size() : 0;
  *counts = SggSplits{};
  for_each_image([&](const SggImage& im, bool hidden) {
    if (im.split == "val") (hidden ? counts->val_unread : counts->num_val_im) += 1;
    if (im.split == "train" && usable(im) && !AnyRelatedBoxesOverlap(im)) ++counts->train_non_overlap;
  });
  std::map<std::string, size_t> object_count, predicate_count, attribute_count;
  const fs::path h5 = dir / "sgg" / "VG-SGG-with-attri.h5";
  const std::string tmp = h5.string() + ".part";
  const fs::path image_data = dir / "sgg" / "image_data.json";
  const hid_t file = H5Fcreate(tmp.c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  if (file < 0) Fail(tmp, ": cannot create the HDF5 file");
  try {
    Column split(file, "split", n, 0, tmp), first_box(file, "img_to_first_box", n, 0, tmp),
        last_box(file, "img_to_last_box", n, 0, tmp),
        first_rel(file, "img_to_first_rel", n, 0, tmp),
        last_rel(file, "img_to_last_rel", n, 0, tmp), labels(file, "labels", boxes, 1, tmp),
        attrs(file, "attributes", boxes, 10, tmp), b1024(file, "boxes_1024", boxes, 4, tmp),
        b512(file, "boxes_512", boxes, 4, tmp), rels(file, "relationships", nrel, 2, tmp),
        predicates(file, "predicates", nrel, 1, tmp);
    int32_t base = 0, rel_base = 0;
    WriteFileWhole(image_data.string(), [&](std::ostream& data) {
      data << '[';
      bool first = true;
      for_each_image([&](const SggImage& im, bool hidden) {
        split.Add(hidden ? 1 : im.split == "test" ? 2 : 0);
        const auto nb = static_cast<int32_t>(im.boxes.size());
        first_box.Add(nb ? base : -1);
        last_box.Add(nb ? base + nb - 1 : -1);
        const double side = std::max(im.width, im.height);
        for (size_t k = 0; k < im.boxes.size(); ++k) {
          const auto& [x, y, w, h] = im.boxes[k];
          labels.Add(im.labels[k]);
          ++object_count[categories[im.labels[k] - 1]["name"].get<std::string>()];
          attrs.Add(im.attributes[k]);
          for (int a = 1; a < 10; ++a) attrs.Add(0);
          if (im.attributes[k] > 0) ++attribute_count[attributes[im.attributes[k] - 1]];
          // Centre x, y, width, height at the scale where the longer side is 1024 (512): the
          // loaders undo it with box / 1024 * max(w, h) and need w, h > 0.
          for (const auto& [scale, column] :
               {std::pair<double, Column*>{1024, &b1024}, std::pair<double, Column*>{512, &b512}}) {
            const double f = scale / side;
            column->Add(static_cast<int32_t>(std::lround((x + 0.5 * w) * f)));
            column->Add(static_cast<int32_t>(std::lround((y + 0.5 * h) * f)));
            column->Add(std::max<int32_t>(1, static_cast<int32_t>(std::lround(w * f))));
            column->Add(std::max<int32_t>(1, static_cast<int32_t>(std::lround(h * f))));
          }
        }
        const auto nr = static_cast<int32_t>(im.relationships.size());
        first_rel.Add(nr ? rel_base : -1);
        last_rel.Add(nr ? rel_base + nr - 1 : -1);
        for (const auto& [s, o, p] : im.relationships) {
          rels.Add(base + s);
          rels.Add(base + o);
          predicates.Add(p);
          ++predicate_count[ExportPredicates()[p - 1]];
        }
        base += nb, rel_base += nr;
        data << (first ? "" : ",")
             << Json({{"width", im.width},
                      {"height", im.height},
                      {"image_id", im.id},
                      {"url", im.file},
                      {"coco_id", nullptr},
                      {"flickr_id", nullptr}})
                    .dump();
        first = false;
        // The loaders open VG_100K/<image_id>.jpg: a link to the exported image.
        const fs::path link = dir / "sgg" / "VG_100K" / (std::to_string(im.id) + ".jpg");
        std::error_code ec;
        fs::remove(link, ec);
        fs::create_hard_link(dir / "images" / im.file, link, ec);
        if (ec) fs::copy_file(dir / "images" / im.file, link);
      });
      data << "]\n";
    });
    for (Column* c : {&split, &first_box, &last_box, &first_rel, &last_rel, &labels, &attrs, &b1024,
                      &b512, &rels, &predicates}) {
      c->Flush();
    }
  } catch (...) {
    H5Fclose(file);
    fs::remove(tmp);
    throw;
  }
  if (H5Fclose(file) < 0) Fail(tmp, ": cannot close the HDF5 file (disk full?)");
  fs::rename(tmp, h5);

  Json dicts = {{"label_to_idx", Json::object()},     {"idx_to_label", Json::object()},
                {"predicate_to_idx", Json::object()}, {"idx_to_predicate", Json::object()},
                {"attribute_to_idx", Json::object()}, {"idx_to_attribute", Json::object()}};
  for (size_t k = 0; k < categories.size(); ++k) {
    const std::string name = categories[k]["name"];
    dicts["label_to_idx"][name] = k + 1;
    dicts["idx_to_label"][std::to_string(k + 1)] = name;
  }
  for (size_t k = 0; k < ExportPredicates().size(); ++k) {
    dicts["predicate_to_idx"][ExportPredicates()[k]] = k + 1;
    dicts["idx_to_predicate"][std::to_string(k + 1)] = ExportPredicates()[k];
  }
  for (size_t k = 0; k < attributes.size(); ++k) {
    dicts["attribute_to_idx"][attributes[k]] = k + 1;
    dicts["idx_to_attribute"][std::to_string(k + 1)] = attributes[k];
  }
  dicts["object_count"] = object_count;
  dicts["predicate_count"] = predicate_count;
  dicts["attribute_count"] = attribute_count;
  WriteFileWhole((dir / "sgg" / "VG-SGG-dicts-with-attri.json").string(), dicts.dump() + "\n");
}

class SggWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    fs::create_directories(begin.out / "sgg" / "VG_100K");
    images_ = std::make_unique<Spools>(begin.spool, "sgg");
  }
  void View(const ExportView& view) override {
    const SggImage image = SggImage::FromView(view);
    (*images_)[view.split].Add(image.ToJson());
    boxes_ += image.boxes.size();
    relationships_ += image.relationships.size();
  }
  void End(ExportResult* result) override {
    SggSplits c;
    WriteSgg(*images_, boxes_, relationships_, begin_->out, begin_->categories, begin_->materials,
             &c);
    result->sgg_num_val = c.num_val_im;
    const std::string dir = (begin_->out / "sgg").string() + "/";
    std::string note = "sgg: " + dir + " for Scene-Graph-Benchmark's VGDataset / load_graphs: ";
    if (c.num_val_im > 0) {
      note += "give num_val_im = " + std::to_string(c.num_val_im) +
              " (the val views with relationships, first)";
    } else {
      note += std::string(c.val_unread > 0 ? "no val view has relationships"
                                             : "the export has no val views") +
              ", so there is no val split: a loader given num_val_im = 0 reads its val as the "
              "whole train split";
    }
    if (c.val_unread > 0) {
      note += "; " + std::to_string(c.val_unread) +
              " val views without boxes or relationships are flagged 1, in no split";
    }
    if (c.train_non_overlap > 0) {
      note += "; with filter_non_overlap (its default for train) it also drops " +
              std::to_string(c.train_non_overlap) +
              " train views whose related boxes never overlap (and, with filter_empty_rels="
              "False, the train views without relationships)";
    }
    result->notes.push_back(note);
  }

 private:
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spools> images_;
  size_t boxes_ = 0, relationships_ = 0;  // totals over the spooled images: the datasets' sizes
};

}  // namespace

std::unique_ptr<ExportWriter> MakeSggWriter() { return std::make_unique<SggWriter>(); }

// The loaders know three splits, by their flags.
void CheckSggOptions(const ExportOptions& options) { CheckLoaderSplits(options, "sgg"); }

}  // namespace sg3d
