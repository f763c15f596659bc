// The views of an export (docs/EXPORT.md, "Views"): the --views specs parsed, the views of one
// panorama listed in the files' order, and each view's pixels (sampled, resampled or rendered).
// Export-internal.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "db/readers.h"
#include "export/writer.h"
#include "framing/frame_sampler.h"
#include "framing/frame_set.h"
#include "geometry/mesh.h"
#include "query/camera_spec.h"
#include "raycast/raycast_scene.h"
#include "util/image.h"

namespace sg3d {

// sample:N[,fov=A-B][,pitch=A-B][,size=S|WxH][,seed=K]
struct ViewSample {
  int n = 0;
  double fov_lo = 60, fov_hi = 90, pitch_lo = -15, pitch_hi = 15;
  int size = 512;    // width, px
  int height = 512;  // px: a square view unless size=WxH
  uint64_t seed = 1;
};

struct ViewSpecs {
  bool panoramas = false;
  bool images = false;  // every posed pinhole camera's own image, as it was taken
  int crops = 0;        // crops[:SIZE]: each object's verification view, SIZE px (0: none)
  // crops:...,every: one from every panorama that sees the object, not only the best one.
  bool crops_every = false;
  std::vector<ViewSample> samples;
  std::vector<std::pair<std::string, std::vector<FrameSpec>>> frame_sets;  // name, frames
  std::vector<query::CameraSpec> cameras;                                  // from cameras:FILE
  // Per camera of the file: the stored panorama it names (its name, or its id as text), or "":
  // camera JSON. A named one is that panorama's own view, resolved in each building.
  std::vector<std::string> camera_names;
  std::string cameras_file;

  // Views made of each panorama (cameras:FILE not counted: they belong to one each).
  size_t PerPanorama() const;
};

// Fails naming the spec and what was expected.
ViewSpecs ParseViews(const std::vector<std::string>& specs);

// Cameras of cameras:FILE belong to the nearest panorama (its room, its split); one at its
// centre (within 5 cm) takes its pixels, one elsewhere has none of its own: rendered from the
// mesh with --render, else refused naming the file and the camera. A named one belongs to the
// panorama of that name or id (db::FindCamera), and fails naming the file and the entry.
struct CameraOwners {
  std::vector<int> panorama;  // index into the panoramas, per camera
  std::vector<bool> rendered;
  bool any_rendered() const;
};
CameraOwners AssignCameras(db::Database& db, const ViewSpecs& specs,
                           const std::vector<db::PanoramaRow>& panoramas, bool render);

// One view of a panorama.
struct ViewSource {
  std::string name;  // unique within its panorama: "pano", "<set>_<suffix>", "s<k>", "c<k>"
  query::CameraSpec spec;
  ExportJson view;                        // its "view" record
  std::optional<FrameSpec> frame;         // sampled by the frame sampler
  bool resample = false, render = false;  // along each pixel's ray / from the mesh
};

// An object's verification view (crops): the object and its box, on the camera whose final
// instance of it is largest (with crops:...,every, on each camera with an instance of it).
struct ObjectCrop {
  int64_t object = 0;
  Eigen::AlignedBox3d box;
};

// The views of panorama `index` (posed `pose`; `stored` its stored camera), in the order the
// files list them: the panorama, frame sets, cameras of the file, samples, crops (`crops`: the
// objects whose verification view is this panorama's).
std::vector<ViewSource> ListViews(const ViewSpecs& specs, const CameraOwners& owners,
                                  const db::PanoramaRow& pano, size_t index, const Pose& pose,
                                  const query::CameraSpec& stored, const std::string& building,
                                  const std::vector<ObjectCrop>& crops = {});

// The pixels of one panorama's views: its image, the frame sampler prepared once for all its
// sampled views, the mesh for rendered ones.
// The crops on a posed pinhole image of lens `lens` at `pose`: tiles of the image itself
// (framing/frame_set.h ImageCropFrame), named "o<object>"; an object whose box is out of the
// image has none.
std::vector<ViewSource> ImageCropViews(const PinholeModel& lens, const Pose& pose,
                                       const std::vector<ObjectCrop>& crops);

class ViewPixels {
 public:
  // `mesh` and `scene` may be null when no view is rendered.
  ViewPixels(const db::PanoramaRow& pano, const Pose& pose, const std::vector<ViewSource>& views,
             const Mesh* mesh, const RaycastScene* scene);
  // Writes the view's image as a JPEG, whole (a temporary name, renamed).
  void Write(const ViewSource& view, const std::filesystem::path& path, int quality) const;

 private:
  Image8 image_;
  Pose pose_;
  std::unique_ptr<FrameSampler> sampler_;
  const Mesh* mesh_;
  const RaycastScene* scene_;
};

// A name for files: letters, digits, '-' and '_' kept, everything else '_'.
std::string FileSafe(const std::string& s);
// A JPEG written whole: it ends with the end-of-image marker.
bool JpegComplete(const std::filesystem::path& path);
ExportJson PoseJson(const Pose& p);

}  // namespace sg3d
