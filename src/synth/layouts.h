// A synthetic building written in a dataset's own layout (`sg3d synth --layout`,
// docs/DATASETS.md), so that each reader round-trips on a building whose truth is known.
#pragma once

#include <string>

namespace sg3d {

struct LayoutResult {
  std::string folder;  // the dataset folder to give `sg3d ingest --format`
  std::string format;
  size_t panoramas = 0, objects = 0, rooms = 0;
};

// Writes the synthetic scan of `scan_dir` (as Synthesize wrote it: scan.json, mesh, panoramas,
// gt.db) under `out_dir` in `format`'s layout: its mesh, its panoramas (re-encoded losslessly
// as PNG where the dataset uses PNG), its registered poses and the ground truth as the
// dataset's annotations. Files follow the datasets' own field for field.
LayoutResult WriteLayout(const std::string& format, const std::string& scan_dir,
                         const std::string& out_dir);

}  // namespace sg3d
