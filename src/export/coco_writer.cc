// The COCO instances files (docs/EXPORT.md): coco/instances_<split>.json for every split,
// streamed from spools at the end with the keys in pycocotools' order.
#include <filesystem>

#include "export/writer.h"
#include "util/file_whole.h"

namespace sg3d {
namespace {

class CocoWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    begin_ = &begin;
    std::filesystem::create_directories(begin.out / "coco");
    images_ = std::make_unique<Spools>(begin.spool, "images");
    annotations_ = std::make_unique<Spools>(begin.spool, "annotations");
  }
  void View(const ExportView& view) override {
    for (const ExportJson& a : *view.objects) (*annotations_)[view.split].Add(a);
    (*images_)[view.split].Add(*view.image);
  }
  void End(ExportResult*) override {
    // COCO's keys, then "predicates".
    for (const std::string& split : begin_->splits) {
      const auto path = begin_->out / "coco" / ("instances_" + split + ".json");
      WriteFileWhole(path.string(), [&](std::ostream& o) {
        WriteCocoHead(o, &(*images_)[split], &(*annotations_)[split], begin_->categories);
        o << ",\"predicates\":" << ExportJson(ExportPredicates()).dump() << "}\n";
      });
    }
  }

 private:
  const ExportBegin* begin_ = nullptr;
  std::unique_ptr<Spools> images_, annotations_;
};

}  // namespace

std::unique_ptr<ExportWriter> MakeCocoWriter() { return std::make_unique<CocoWriter>(); }

}  // namespace sg3d
