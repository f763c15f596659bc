// The dataset format table (docs/ARCHITECTURE.md, "A new dataset reader"): the one list of the
// layouts sg3d reads. `ingest`, `build`, `truth` and `convert --format`, `batch plan` and
// `synth --layout` all read it; a new reader is its own file and one entry here.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "scan/scan.h"

namespace sg3d {

struct SourceOptions;

// What `sg3d synth --layout` wrote.
struct LayoutResult {
  std::string folder;  // the dataset folder to give `sg3d ingest --format`
  size_t panoramas = 0, objects = 0, rooms = 0;
};

struct DatasetFormat {
  std::string name;     // what --format takes
  std::string summary;  // one line for --help and docs
  // Reads a building's folder into a Scan (docs/DATASETS.md); throws sg3d::Error naming the
  // file, the field and what was expected.
  Scan (*read)(const std::string& src, const SourceOptions& options) = nullptr;
  // The file whose presence marks a building folder of this layout (`sg3d batch plan`).
  std::filesystem::path (*marker)(const std::filesystem::path& building_dir) = nullptr;
  // Writes the synthetic scan of `scan_dir` (scan.json, mesh, panoramas, gt.db) in this layout
  // under `out_dir` (`sg3d synth --layout`, round-trip tests); null where there is none.
  LayoutResult (*write_layout)(const std::string& scan_dir, const std::string& out_dir) = nullptr;
};

using DatasetFormats = std::vector<DatasetFormat>;

// native, gibson, 2d3ds, matterport, zind, nerfstudio, colmap: the order help texts list them
// in. Tests may add their own to a copy (SourceOptions::formats).
const DatasetFormats& DefaultDatasetFormats();

// The entry named `name`; fails naming `option` and listing the table's names.
const DatasetFormat& FindDatasetFormat(const DatasetFormats& formats, const std::string& name,
                                       const std::string& option = "--format");
// "native, gibson, ...", or only those with a layout writer.
std::string DatasetFormatNames(const DatasetFormats& formats, bool with_layout = false);

}  // namespace sg3d
