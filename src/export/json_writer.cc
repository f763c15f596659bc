// One JSON per view (docs/EXPORT.md): json/<file>.json holds the view's image record, objects
// relationships and the structure it sees (stuff); --resume reads these records back.
#include <filesystem>

#include "export/writer.h"
#include "util/file_whole.h"

namespace sg3d {
namespace {

class JsonWriter : public ExportWriter {
 public:
  void Begin(const ExportBegin& begin) override {
    dir_ = begin.out / "json";
    std::filesystem::create_directories(dir_);
  }
  void View(const ExportView& view) override {
    if (view.resumed) return;  // its record is what it was taken from
    const ExportJson j = {{"image", *view.image},
                          {"objects", *view.objects},
                          {"relationships", *view.relationships},
                          {"stuff", *view.stuff}};
    WriteFileWhole((dir_ / (view.file + ".json")).string(), j.dump(1) + "\n");
  }
  void End(ExportResult*) override {}

 private:
  std::filesystem::path dir_;
};

}  // namespace

std::unique_ptr<ExportWriter> MakeJsonWriter() { return std::make_unique<JsonWriter>(); }

}  // namespace sg3d
