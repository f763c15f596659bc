// Training data for 2D models (docs/EXPORT.md): views of one or more buildings with their
// objects, masks and relationships, computed by the query layer, in the files training code
// reads. Each file format is a writer (export/writer.h) in the format table below: Export()
// lists the views, computes each view's labels once and hands them to every chosen writer.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "framing/frame_set.h"
#include "query/camera_spec.h"

namespace sg3d {

struct ExportOptions {
  // Views, combinable: "panoramas" (the stored panoramas), "frames:SET" (the frame stage's
  // frames of each panorama: paper225, cube6, custom), "sample:N[,fov=A-B][,pitch=A-B]
  // [,size=S|WxH][,seed=K]" (N pinhole views at each panorama's centre: yaw uniform, field of
  // view (horizontal) and pitch uniform in the ranges, degrees; pixels from the panorama),
  // "cameras:FILE" (a JSON list of the query layer's camera JSON, docs/QUERY.md).
  std::vector<std::string> views = {"panoramas"};
  std::vector<std::string> formats = {"coco", "json"};  // names of the format table
  std::string source = "automatic";  // objects exported: automatic (and manual), ground_truth
  double min_score = 0;              // objects scored below are left out
  bool accepted_only = false;        // only objects a person accepted (object.review, sg3d serve)
  int64_t min_visible_pixels = 1;    // objects showing fewer pixels in a view are left out of it
  double min_visible_fraction = 0;   // or less of their amodal mask
  // "occludes" only where the occluder hides at least this share of the occludee's amodal mask
  // (0: from one pixel on).
  double min_occlusion_fraction = 0;
  std::vector<std::string> classes;  // only these (COCO names); empty: all
  // Splits "name=share,..." (shares sum to 1) and what a split keeps whole: every view of a
  // room (room) or of a building (building) lands in one split. Deterministic for the seed.
  std::string split = "train=1";
  std::string split_by = "room";
  uint64_t seed = 1;
  int jpeg_quality = 92;
  bool render = false;  // cameras:FILE away from every panorama: render the mesh's colours
  // How this run writes, not what it writes (left out of ToJson):
  bool force = false;  // write into a non-empty folder
  // Continue an export into the same folder with the same options: a view whose JSON record and
  // whole image are there is taken from them, not made again. Needs the json format.
  bool resume = false;

  // Checks against the default format table (Export checks against the one it is given).
  void Check() const;
  // What the export is made of: every field but force and resume, as a JSON object (export.json
  // holds it, with the databases). FromJson reads it back, field for field; a field missing
  // keeps its default, a mistyped one fails naming it (util/json_fields.h, OptionsJson).
  std::string ToJson() const;
  static ExportOptions FromJson(const std::string& text);
};

struct ExportResult {
  size_t views = 0, objects = 0, relationships = 0;
  size_t sgg_num_val = 0;  // the sgg loaders' num_val_im: val images come first
  size_t resumed = 0;      // views taken from an earlier run (--resume)
  std::map<std::string, size_t> per_predicate, per_split;
  std::vector<std::string> notes;  // lines the writers add for people (what a loader assumes)
};

class ExportWriter;  // export/writer.h

// One entry of the format table: the name --format takes, a line for --help, the writer, and
// the option checks the format needs beyond ExportOptions::Check (may be empty).
struct ExportFormat {
  std::string name;
  std::string summary;
  std::function<std::unique_ptr<ExportWriter>()> make;
  std::function<void(const ExportOptions&)> check;
  bool resumable = false;  // its per-view files are what --resume reads back (json)
  // It needs the stuff's amodal masks (one more cast per view): the views' stuff records then
  // carry amodal_segmentation and amodal_area.
  bool amodal_stuff = false;
};

// The formats sg3d writes: coco, sgg, json, sgg_coco, reltr. Tests may add their own to a copy.
const std::vector<ExportFormat>& DefaultExportFormats();

// Writes OUT/images/*.jpg, OUT/export.json and each chosen format's files. Files are written
// under temporary names and renamed when whole. Fails naming the database, the view spec or the
// file.
ExportResult Export(const std::vector<std::string>& databases, const std::string& out,
                    const ExportOptions& options,
                    const std::vector<ExportFormat>& formats = DefaultExportFormats());

// The predicates, in the order of their ids (1-based in the files).
const std::vector<std::string>& ExportPredicates();

}  // namespace sg3d
