// SGG-Benchmark's COCO layout (docs/EXPORT.md, sgg_coco/), as its RelationDataset reads it
// (sgg_benchmark/data/datasets/data.py, data/build.py): per split a folder <split>/ holding
// _annotations.coco.json and the split's images. Beside COCO's keys the file has
// `rel_categories` ({id, name}, ids from 1: the loader puts its background at 0) and
// `rel_annotations` ({id, image_id, subject_id, object_id, predicate_id}, subject and object by
// the ids of the image's annotations).
#include <filesystem>
#include <map>

#include "export/writer.h"
#include "util/file_whole.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;

class SggCocoWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    for (const std::string& split : begin.splits) fs::create_directories(Dir(split));
    images_ = std::make_unique<Spools>(begin.spool, "sgg_coco_images");
    annotations_ = std::make_unique<Spools>(begin.spool, "sgg_coco_annotations");
    relations_ = std::make_unique<Spools>(begin.spool, "sgg_coco_relations");
  }
  void View(const ExportView& view) override {
    std::map<int64_t, int64_t> annotation_of;  // object id → its annotation id in this view
    for (const ExportJson& a : *view.objects) {
      annotation_of[a["object_id"].get<int64_t>()] = a["id"].get<int64_t>();
      (*annotations_)[view.split].Add(a);
    }
    const ExportJson& image = *view.image;
    for (const ExportJson& r : *view.relationships) {
      (*relations_)[view.split].Add(
          {{"id", next_relation_++},
           {"image_id", image["id"]},
           {"subject_id", annotation_of.at(r["subject"].get<int64_t>())},
           {"object_id", annotation_of.at(r["object"].get<int64_t>())},
           {"predicate_id", PredicateIndex(r["predicate"]) + 1}});
    }
    (*images_)[view.split].Add(image);
    // The loader opens img_dir/file_name with img_dir the split's folder: a link to the image.
    const fs::path link = Dir(view.split) / (view.file + ".jpg");
    std::error_code ec;
    fs::remove(link, ec);
    fs::create_hard_link(begin_->out / "images" / (view.file + ".jpg"), link, ec);
    if (ec) fs::copy_file(begin_->out / "images" / (view.file + ".jpg"), link);
  }
  void End(ExportResult* result) override {
    ExportJson rel_categories = ExportJson::array();
    for (size_t k = 0; k < ExportPredicates().size(); ++k) {
      rel_categories.push_back({{"id", k + 1}, {"name", ExportPredicates()[k]}});
    }
    for (const std::string& split : begin_->splits) {
      WriteFileWhole((Dir(split) / "_annotations.coco.json").string(), [&](std::ostream& o) {
        WriteCocoHead(o, &(*images_)[split], &(*annotations_)[split], begin_->categories);
        o << ",\"rel_categories\":" << rel_categories.dump() << ",\"rel_annotations\":[";
        (*relations_)[split].CopyAsArray(o);
        o << "]}\n";
      });
    }
    result->notes.push_back("sgg_coco: " + (begin_->out / "sgg_coco").string() +
                            "/ for SGG-Benchmark's RelationDataset (datasets.type coco, "
                            "datasets.data_dir this folder)");
  }

 private:
  fs::path Dir(const std::string& split) const { return begin_->out / "sgg_coco" / split; }
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spools> images_, annotations_, relations_;
  int64_t next_relation_ = 1;
};

}  // namespace

std::unique_ptr<ExportWriter> MakeSggCocoWriter() { return std::make_unique<SggCocoWriter>(); }

}  // namespace sg3d
