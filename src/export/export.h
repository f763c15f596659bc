// Training data for 2D models (docs/EXPORT.md): views of one or more buildings with their
// objects, masks and relationships, computed by the query layer, in the files training code
// reads (COCO instances, one JSON per image).
#pragma once

#include <cstdint>
#include <map>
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
  std::vector<std::string> formats = {"coco", "json"};  // coco, sgg, json
  std::string source = "automatic";  // objects exported: automatic (and manual), ground_truth
  double min_score = 0;              // objects scored below are left out
  bool accepted_only = false;        // only objects a person accepted (object.review, sg3d serve)
  int64_t min_visible_pixels = 1;    // objects showing fewer pixels in a view are left out of it
  double min_visible_fraction = 0;   // or less of their amodal mask
  std::vector<std::string> classes;  // only these (COCO names); empty: all
  // Splits "name=share,..." (shares sum to 1) and what a split keeps whole: every view of a
  // room (room) or of a building (building) lands in one split. Deterministic for the seed.
  std::string split = "train=1";
  std::string split_by = "room";
  uint64_t seed = 1;
  int jpeg_quality = 92;
  bool force = false;   // write into a non-empty folder
  bool render = false;  // cameras:FILE away from every panorama: render the mesh's colours
  // Continue an export into the same folder with the same options: a view whose JSON record and
  // whole image are there is taken from them, not made again. Needs the json format.
  bool resume = false;

  void Check() const;
};

struct ExportResult {
  size_t views = 0, objects = 0, relationships = 0;
  size_t sgg_num_val = 0;  // the sgg loaders' num_val_im: val images come first
  size_t resumed = 0;      // views taken from an earlier run (--resume)
  std::map<std::string, size_t> per_predicate, per_split;
};

// Writes OUT/images/*.jpg, OUT/coco/instances_<split>.json and OUT/json/<image>.json. Files are
// written under temporary names and renamed when whole. Fails naming the database, the view
// spec or the file.
ExportResult Export(const std::vector<std::string>& databases, const std::string& out,
                    const ExportOptions& options);

// The predicates, in the order of their ids (1-based in the files).
const std::vector<std::string>& ExportPredicates();

// The pinhole camera of a frame of a panorama posed `pose` (the frame stage's convention: the
// frame sampler's pixels are this camera's).
query::CameraSpec FrameCamera(const Pose& pose, const FrameSpec& frame);

}  // namespace sg3d
