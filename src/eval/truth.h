// A ground-truth database for any scan (docs/EVALUATION.md, "Ground truth for any scan"): the
// scan ingested (its rooms and their categories from its room label file), objects from a
// per-face object label file, and each panorama's true instances cast from its pose, so that
// `sg3d eval --gt` scores a build of the same mesh in both modalities.
#pragma once

#include <string>
#include <vector>

#include "datasets/ingest.h"
#include "db/database.h"

namespace sg3d {

struct TruthResult {
  size_t objects = 0, rooms = 0, instances = 0, panoramas = 0;
  size_t structure_faces = 0;  // faces labelled wall, floor, ceiling, door or window
};

// Writes, into a database the ingest stage filled, objects (source ground_truth) from
// `object_labels` — one line per face: the object's name, a tab and its COCO class, or "-" —
// and the structure's classes (face_structure, source ground_truth) from the lines whose class
// is wall, floor, ceiling, door or window,
// and the ground-truth panorama instances; the scan's rooms become the truth's. One
// transaction ("truth" in stage_run); on any error (the file names the line) nothing is written.
// `classes`, where not empty, is the vocabulary the labels come from (a dataset annotated with
// fewer classes than COCO): recorded with the truth, eval scores predictions of these only.
TruthResult BuildTruth(db::Database& db, const std::string& object_labels,
                       const std::vector<std::string>& classes = {});

// The attributes and relations stages, with their defaults, on a ground truth: its objects'
// and rooms' measures, the object and room pairs (same room, magnitudes, distances, support,
// containment) and the boxes, so that an export or a query of the truth is as rich as one of a
// build. sg3d synth's gt.db and sg3d truth run it. Returns the object pairs written.
size_t CompleteTruth(db::Database& db);

// `sg3d truth`: a new database `db_path` (which must not exist) holding the scan of `ingest`
// ingested (a dataset's annotated rooms as the truth's rooms) and BuildTruth's rows from
// `object_labels`, or from the dataset reader's own object annotations when that is empty,
// completed by CompleteTruth. On
// any error no file is left behind.
struct TruthDatabaseResult {
  IngestResult ingested;
  TruthResult truth;
};
TruthDatabaseResult WriteTruthDatabase(const std::string& db_path, IngestOptions ingest,
                                       std::string object_labels);

}  // namespace sg3d
