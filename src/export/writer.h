// The export writer interface (docs/EXPORT.md, "A new format"): one writer per file format,
// listed in the format table (export.h). Export-internal: its records are nlohmann JSON, as the
// files are; only the export library and its tests include it.
#pragma once

#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "export/export.h"

namespace sg3d {

using ExportJson = nlohmann::ordered_json;

// What every writer is told before the first view.
struct ExportBegin {
  std::filesystem::path out;                // the export's folder
  std::filesystem::path spool;              // a scratch folder, removed when the export ends
  std::vector<std::string> splits;          // the --split names, in their order
  ExportJson categories;                    // COCO categories (id, name, supercategory) by id
  std::vector<std::string> materials;       // material names by name: the sgg attributes
};

// One view with its labels: made in this run, or taken from an earlier run's record
// (--resume), the same fields either way.
struct ExportView {
  std::string split;
  std::string file;  // images/<file>.jpg (written before the writers see the view)
  const ExportJson* image = nullptr;          // the COCO image record
  const ExportJson* objects = nullptr;        // its annotations (COCO fields, amodal, object id)
  const ExportJson* relationships = nullptr;  // {subject, predicate, object[, fraction]}
  // The structure the view sees, per class: {class (wall, floor, ceiling, door, window),
  // segmentation (COCO RLE), area, bbox}; disjoint from the objects' visible masks.
  const ExportJson* stuff = nullptr;
  // Per annotation, in the same order: the object's 1-based class index and 1-based material
  // (0: none), as the scene-graph files number them.
  std::vector<int> labels, attributes;
  bool resumed = false;
};

class ExportWriter {
 public:
  virtual ~ExportWriter() = default;
  // Makes the format's folders (the export's folder exists).
  virtual void Begin(const ExportBegin& begin) = 0;
  virtual void View(const ExportView& view) = 0;
  // Writes what the views made; may fill in the result's format-specific figures.
  virtual void End(ExportResult* result) = 0;
};

// The writers of the default table (coco_writer.cc, sgg_writer.cc, json_writer.cc, ...).
std::unique_ptr<ExportWriter> MakeCocoWriter();
std::unique_ptr<ExportWriter> MakeSggWriter();
std::unique_ptr<ExportWriter> MakeJsonWriter();
std::unique_ptr<ExportWriter> MakeSggCocoWriter();  // sgg_coco_writer.cc
std::unique_ptr<ExportWriter> MakeRelTrWriter();    // reltr_writer.cc
std::unique_ptr<ExportWriter> MakeKinsWriter();     // amodal_writer.cc
std::unique_ptr<ExportWriter> MakeCocoaWriter();    // amodal_writer.cc
std::unique_ptr<ExportWriter> MakePsgWriter();      // psg_writer.cc
void CheckSggOptions(const ExportOptions& options);
// Fails unless every --split name is train, val or test: the loaders of `format` know no other.
void CheckLoaderSplits(const ExportOptions& options, const char* format);

// Records written one JSON line each to a file under the spool folder as the views are made,
// and read back once at the end: memory stays flat in the number of views.
class Spool {
 public:
  explicit Spool(std::filesystem::path path);
  void Add(const ExportJson& record);
  size_t size() const { return count_; }
  // Calls f(record) for each record, in order.
  template <typename F>
  void ForEach(F&& f) {
    for (std::ifstream in = Reopen(); std::getline(in, line_);) f(ExportJson::parse(line_));
  }
  // The records as the elements of a JSON array, appended to `to`.
  void CopyAsArray(std::ostream& to);

 private:
  std::ifstream Reopen();
  std::filesystem::path path_;
  std::ofstream out_;
  std::string line_;
  size_t count_ = 0;
};

// A relationship's predicate as its 0-based index in ExportPredicates() (the files number
// them from 1 or 0 as their loaders do).
int PredicateIndex(const ExportJson& predicate);

// The head every COCO-based file shares, {"info", "licenses", "images", "annotations",
// "categories", in that order: the spools' records (null: none) and `categories`. The caller
// writes its own keys after it, then the closing brace.
void WriteCocoHead(std::ostream& o, Spool* images, Spool* annotations,
                   const ExportJson& categories);

// The spools of one kind of record, one per split.
class Spools {
 public:
  Spools(std::filesystem::path dir, std::string kind)
      : dir_(std::move(dir)), kind_(std::move(kind)) {}
  Spool& operator[](const std::string& split);
  bool has(const std::string& split) const { return spools_.count(split) > 0; }

 private:
  std::filesystem::path dir_;
  std::string kind_;
  std::map<std::string, std::unique_ptr<Spool>> spools_;
};

}  // namespace sg3d
