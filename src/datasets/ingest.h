// Stage 1, ingest (docs/SCAN_FORMAT.md, docs/DATASETS.md): a scan folder, or a dataset's folder
// read in place → building, cameras and mesh rows.
#pragma once

#include <cstdint>
#include <string>

#include "datasets/datasets.h"
#include "db/stage_scope.h"
#include "geometry/mesh.h"
#include "scan/scan.h"

namespace sg3d {

struct IngestOptions {
  std::string scan_dir;      // the folder holding scan.json, or a dataset's folder (source.format)
  SourceOptions source;      // which reader, building name, annotations, work folder
  bool check_images = true;  // image headers must match the declared size
  // Take the dataset's annotated rooms (Scan::truth_rooms_file) as the scan's rooms: used by
  // `sg3d truth` for the ground truth; a build segments rooms itself.
  bool annotated_rooms = false;

  void Check() const;
  std::string ToJson() const;
  static IngestOptions FromJson(const std::string& text);  // ToJson's text back
};

struct IngestResult {
  int64_t building_id = 0;
  size_t panoramas = 0;
  size_t images = 0;
  size_t vertices = 0;
  size_t faces = 0;
  size_t degenerate_faces = 0;
  size_t rooms = 0;                // given with the scan (per-face labels)
  std::string truth_objects_file;  // the dataset's per-face object annotations, if it has some
  std::vector<std::string> truth_classes;  // the classes they can hold (empty: all)
};

// Writes the building, mesh and camera rows of an already validated scan into a database with
// no building (ingest's cleared outputs, a new ground truth), inside the caller's transaction.
// Returns the building id. Also used by synth to write the ground-truth database with the true
// poses.
int64_t WriteScanRows(db::Database& db, const Scan& scan, const Mesh& mesh);

// Reads and validates the whole scan before writing, then writes building, mesh and cameras
// inside `scope`. An existing building (and everything made from it) is replaced. On any
// error nothing is written.
IngestResult RunIngest(db::StageScope& scope, const IngestOptions& options);

}  // namespace sg3d
