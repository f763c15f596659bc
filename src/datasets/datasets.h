// Readers of the datasets' own layouts (docs/DATASETS.md): each turns a dataset folder, read
// in place, into the same in-memory Scan that scan.json gives, with the annotations the
// dataset ships as per-face ground truth (Scan::truth_objects, Scan::truth_rooms).
#pragma once

#include <string>
#include <vector>

#include "scan/scan.h"

namespace sg3d {

struct SourceOptions {
  std::string format = "native";  // native, gibson, 2d3ds, matterport, zind (Formats())
  std::string building;           // building name; empty: the dataset's own (model, area, house)
  // Gibson: the 3D Scene Graph annotation file; empty: SRC/3DSceneGraph_<model>.npz if present.
  std::string annotations;
  // Where readers that must make files put them (Matterport's stitched panoramas, ZInD's mesh);
  // empty: SRC/.sg3d. Made files are reused while their inputs are unchanged.
  std::string work_dir;
  double quaternion_tolerance = 1e-3;  // | |q| − 1 | above this is refused

  void Check() const;
};

// The formats ReadSource knows, in the order help texts list them.
const std::vector<std::string>& Formats();

// Reads SRC in `options.format`; throws sg3d::Error naming the file, the field (or line) and
// what was expected. Every camera passes CheckCamera.
Scan ReadSource(const std::string& src, const SourceOptions& options);

// The readers (datasets/*.cc).
Scan ReadGibson(const std::string& src, const SourceOptions& options);
Scan Read2d3ds(const std::string& src, const SourceOptions& options);
Scan ReadMatterport(const std::string& src, const SourceOptions& options);
Scan ReadZind(const std::string& src, const SourceOptions& options);

// Runs the embedded 3D Scene Graph helper (scripts/sg3d_npz.py) with Debian's python3:
// `args` after the script; fails naming `what` with the helper's own error line.
void RunNpzHelper(const std::vector<std::string>& args, const std::string& what);

}  // namespace sg3d
