// Readers of the datasets' own layouts (docs/DATASETS.md): each turns a dataset folder, read
// in place, into the same in-memory Scan that scan.json gives, with the annotations the
// dataset ships as per-face ground truth (Scan::truth_objects, Scan::truth_rooms).
#pragma once

#include <string>
#include <vector>

#include "datasets/formats.h"
#include "scan/scan.h"

namespace sg3d {

struct SourceOptions {
  std::string format = "native";  // a name of the format table (formats.h)
  std::string building;           // building name; empty: the dataset's own (model, area, house)
  // Gibson: the 3D Scene Graph annotation file; empty: SRC/3DSceneGraph_<model>.npz if present.
  std::string annotations;
  // Where readers that must make files put them (Matterport's stitched panoramas, ZInD's mesh);
  // empty: SRC/.sg3d. Made files are reused while their inputs are unchanged.
  std::string work_dir;
  double quaternion_tolerance = 1e-3;  // | |q| − 1 | above this is refused
  // The table `format` is looked up in; null: DefaultDatasetFormats(). Not an option people
  // set (ToJson leaves it out): tests add formats of their own through it.
  const DatasetFormats* formats = nullptr;

  void Check() const;
  const DatasetFormats& Table() const { return formats ? *formats : DefaultDatasetFormats(); }
};

// Reads SRC in `options.format`; throws sg3d::Error naming the file, the field (or line) and
// what was expected. Every camera passes CheckCamera.
Scan ReadSource(const std::string& src, const SourceOptions& options);

// `sg3d convert`: SRC read as ReadSource reads it, written as a native scan folder `out` (which
// must not exist): scan.json with the panoramas where they are (absolute paths), mesh.ply in
// sg3d's world frame, and the annotations as per-face label files truth_objects.txt and
// truth_rooms.txt. Returns the scan written; its notes are the reader's.
struct ConvertResult {
  Scan scan;  // as written (dir = out)
  std::vector<std::string> notes, label_files;
  size_t faces = 0;
};
ConvertResult ConvertToNative(const std::string& src, const std::string& out,
                              const SourceOptions& options);

// The readers (datasets/*.cc).
Scan ReadGibson(const std::string& src, const SourceOptions& options);
Scan Read2d3ds(const std::string& src, const SourceOptions& options);
Scan ReadMatterport(const std::string& src, const SourceOptions& options);
Scan ReadZind(const std::string& src, const SourceOptions& options);
Scan ReadNerfstudio(const std::string& src, const SourceOptions& options);
Scan ReadColmap(const std::string& src, const SourceOptions& options);
Scan ReadScannet(const std::string& src, const SourceOptions& options);

// Runs the embedded 3D Scene Graph helper (scripts/sg3d_npz.py) with Debian's python3:
// `args` after the script; fails naming `what` with the helper's own error line.
void RunNpzHelper(const std::vector<std::string>& args, const std::string& what);

}  // namespace sg3d
