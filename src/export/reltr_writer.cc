// RelTR's layout (docs/EXPORT.md, reltr/), which EGTR reads too, as RelTR's CocoDetection
// reads it (datasets/coco.py): COCO files train.json, val.json and test.json beside rel.json,
// {"train" | "val" | "test": {"<image id>": [[subject, object, predicate], ...]},
// "rel_categories": ["__background__", predicates...]}, subject and object the indices of the
// image's annotations in the file's order, the predicate an index into rel_categories. The
// images stay in OUT/images (its img_folder). Only views with boxes and relationships go in:
// the loader turns an image's relation list into a tensor and indexes its columns.
#include <filesystem>
#include <map>

#include "export/writer.h"
#include "util/file_whole.h"

namespace sg3d {
namespace {

namespace fs = std::filesystem;

const char* const kRelTrSplits[] = {"train", "val", "test"};

class RelTrWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    fs::create_directories(begin.out / "reltr");
    images_ = std::make_unique<Spools>(begin.spool, "reltr_images");
    annotations_ = std::make_unique<Spools>(begin.spool, "reltr_annotations");
    relations_ = std::make_unique<Spools>(begin.spool, "reltr_relations");
  }
  void View(const ExportView& view) override {
    if (view.objects->empty() || view.relationships->empty()) {
      ++left_out_;
      return;
    }
    std::map<int64_t, int> index_of;  // object id → its annotation's index in the image
    for (const ExportJson& a : *view.objects) {
      index_of[a["object_id"].get<int64_t>()] = static_cast<int>(index_of.size());
      (*annotations_)[view.split].Add(a);
    }
    ExportJson triples = ExportJson::array();
    for (const ExportJson& r : *view.relationships) {
      triples.push_back({index_of.at(r["subject"].get<int64_t>()),
                         index_of.at(r["object"].get<int64_t>()),
                         PredicateIndex(r["predicate"]) + 1});
    }
    (*relations_)[view.split].Add({{"image_id", (*view.image)["id"]}, {"triples", triples}});
    (*images_)[view.split].Add(*view.image);
  }
  void End(ExportResult* result) override {
    for (const char* split : kRelTrSplits) {
      const bool has = images_->has(split);
      WriteFileWhole((begin_->out / "reltr" / (std::string(split) + ".json")).string(),
                     [&](std::ostream& o) {
                       WriteCocoHead(o, has ? &(*images_)[split] : nullptr,
                                     has ? &(*annotations_)[split] : nullptr, begin_->categories);
                       o << "}\n";
                     });
    }
    WriteFileWhole((begin_->out / "reltr" / "rel.json").string(), [&](std::ostream& o) {
      o << '{';
      for (const char* split : kRelTrSplits) {
        o << '"' << split << "\":{";
        bool first = true;
        if (relations_->has(split)) {
          (*relations_)[split].ForEach([&](const ExportJson& r) {
            o << (first ? "" : ",") << '"' << r["image_id"].get<int64_t>()
              << "\":" << r["triples"].dump();
            first = false;
          });
        }
        o << "},";
      }
      ExportJson categories = ExportJson::array({"__background__"});
      for (const std::string& p : ExportPredicates()) categories.push_back(p);
      o << "\"rel_categories\":" << categories.dump() << "}\n";
    });
    std::string note = "reltr: " + (begin_->out / "reltr").string() +
                       "/ for RelTR and EGTR (--ann_path this folder/, --img_folder " +
                       (begin_->out / "images").string() +
                       "/; its loader picks an image's relations by 'train' or 'val' in the "
                       "annotation file's path: keep those words out of the folders above it)";
    if (left_out_ > 0) {
      note += "; " + std::to_string(left_out_) + " views without boxes or relationships left out";
    }
    result->notes.push_back(note);
  }

 private:
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spools> images_, annotations_, relations_;
  size_t left_out_ = 0;
};

}  // namespace

std::unique_ptr<ExportWriter> MakeRelTrWriter() { return std::make_unique<RelTrWriter>(); }

}  // namespace sg3d
