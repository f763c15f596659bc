// Multi-view consistency (paper §4; docs/MVC.md): panorama instances are voted onto the mesh
// faces each panorama sees, made consistent across views, split into 3D objects and projected
// back, so that 2D and 3D labels agree.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "geometry/structure.h"
#include "raycast/raycast_scene.h"
#include "util/progress.h"
#include "util/rle.h"

namespace sg3d {

struct MvcOptions {
  // "full": weighted votes (view_weights), two rounds (the paper); "none": per-face simple
  // majority of the panorama labels, one round (the paper's "+ Pano Projection" baseline).
  std::string mode = "full";
  // A view's weight on a face (docs/MVC.md, "Weights"): "distance", 1 / camera-to-face-centre
  // distance (the paper); "distance-angle", that × the cosine of the angle between the face's
  // normal and the direction to the camera (at least 0.1), so that a grazing view weighs less
  // than a frontal one. Measured, neither wins on every building: the paper's stays the default.
  std::string view_weights = "distance";
  // The views of a face that take part (votes, views, scores): its strongest this many by
  // weight. Hundreds of frames of a walk see one face; the cost per face stays bounded and the
  // farthest, most grazing views drop out. 0: all.
  int max_views_per_face = 32;
  double weld_tolerance_m = 1e-3;    // vertices closer than this are one vertex
  double bridge_gap_m = 0.06;        // faces of one label closer than this are connected
  double min_object_area_m2 = 0.01;  // smaller 3D components are dropped (leaks, noise)
  // Evidence (docs/MVC.md, "Flukes"): a piece that only one panorama's instance supports is an
  // object when that instance rests on at least this many frames' detections; a piece two or
  // more panoramas support needs no more. A false detection is one frame's; a thing in one
  // panorama of a real scan is seen by the several frames that overlap on it, whatever the
  // detector's score scale.
  int min_single_view_frames = 2;
  // Pieces scored below this are not objects either (0: off; the score is a ranking, on the
  // detector's scale: CenterNet's objects score 0.1–0.2 where the oracle's score 0.6–0.9).
  double min_object_score = 0.0;
  // Pieces of one class up to this far apart are one object when more panoramas see them in one
  // instance than in two (docs/MVC.md, "One object per thing").
  double merge_gap_m = 0.25;
  // Pose refinement (mode "full" only): rounds of labelling → refining every panorama's pose
  // against the objects → labelling again; 0 projects from the registered poses. The
  // correction is bounded: at most max_refine_deg of rotation and max_refine_m of translation.
  int refine_rounds = 2;
  double max_refine_deg = 2.0;
  double max_refine_m = 0.1;
  // A refined pose is kept only when it raises the agreement (share of edge samples whose
  // classes agree) by at least this; on a right pose the search finds about 0.01.
  double min_refine_gain = 0.02;
  // The expected registration error (σ of rotation and of position): the search's prior on the
  // correction. Scans registered by structure from motion or a scanner's tracking are off by
  // tenths of a degree and centimetres.
  double registration_sigma_deg = 0.5;
  double registration_sigma_m = 0.02;
  // A posed RGB-D frame's pose (MvcPanorama::depth_points) is refined against the mesh by its
  // depth instead (point-to-plane ICP, RefinePoseByDepth; when refine_rounds > 0), within the
  // same bounds: depth measures the pose directly, where outlines need objects found first.
  bool depth_refine = true;
  // Whether these options refine RGB-D frames' poses by their depth (and the stage reads depth).
  bool RefinesByDepth() const { return mode == "full" && refine_rounds > 0 && depth_refine; }

  void Check() const;
  std::string ToJson() const;
  static MvcOptions FromJson(const std::string& text);  // ToJson's text back
};

// One panorama as the stage sees it: its registered pose and size, and its instances.
struct MvcInstance {
  std::string cls;
  double score = 0;
  Rle mask;
  int frames = 1;  // frames whose detections made it (its evidence)
};
struct MvcPanorama {
  Pose world_from_camera;
  int width = 0, height = 0;
  std::vector<MvcInstance> instances;
  std::optional<PinholeModel> pinhole;  // a posed pinhole image's lens; none for a panorama
  // A posed RGB-D frame's depth, sampled: points in the camera frame (m, z forward); empty: none.
  std::vector<Eigen::Vector3f> depth_points;
  CameraModel Model() const {
    if (pinhole) return *pinhole;
    return EquirectangularModel(width, height);
  }
};

struct MvcObject {
  std::string cls;
  double score = 0;
  int views = 0;   // panoramas with an instance of its class that covers it
  int frames = 0;  // frames behind those instances, summed
  std::vector<uint32_t> faces;
  // Rejected pieces only: why the piece is not an object (docs/MVC.md).
  std::string rejected;
};

// A panorama's pose as refined against the mesh's objects (identity correction where refining
// found nothing better). agreement: share of the sampled pixels near label edges whose
// panorama class equals the class of the object their 3D point belongs to.
struct MvcPose {
  Pose refined;
  double rotation_deg = 0, translation_m = 0;  // the correction, registered → refined
  double agreement_before = 0, agreement_after = 0;
  size_t samples = 0;
  // Refined by depth (RefinePoseByDepth): then agreement is the share of the depth samples
  // within 5 cm of the mesh along their rays, and samples their count.
  bool by_depth = false;
};

struct MvcResult {
  std::vector<MvcObject> objects;
  std::vector<MvcObject> rejected;  // pieces the rule kept out of the graph, with the reason
  std::vector<MvcPose> poses;       // per panorama; empty unless poses were refined
  // Per panorama, back-projected: one mask per object visible in it (object index, mask).
  std::vector<std::vector<std::pair<int, Rle>>> projected;
  std::vector<StructureClass> structure;  // per face (geometry/structure.h)
};

// `progress`, if given, counts panorama passes: (1 + 2 × refinement rounds + 1) per panorama.
MvcResult MultiViewConsistency(const Mesh& mesh, const std::vector<MvcPanorama>& panoramas,
                               const MvcOptions& options, Progress* progress = nullptr);
size_t MvcPasses(const MvcOptions& options);  // passes per panorama, as counted

// One panorama's pose refined against objects on the mesh: face_class[f] is the class label
// (1..K, 0 background) of face f and face_object[f] its object (−1 none); pixel_class[i] the
// class label of image pixel i (its instance's class, 0 background), W × H row-major, W × H
// the model's (a panorama or a pinhole image). A bounded pattern search over the six pose
// parameters maximises the agreement of the two at pixels near either's label edges
// (docs/MVC.md, "Pose refinement").
MvcPose RefinePose(const RaycastScene& scene, const Pose& registered, const CameraModel& model,
                   const std::vector<int>& face_class, const std::vector<int>& face_object,
                   const std::vector<int>& pixel_class, const MvcOptions& options);

// A posed RGB-D frame's pose refined against the mesh by its depth samples (`points`, camera
// frame): point-to-plane ICP, each point paired with the mesh point its ray from the camera
// centre meets, pairs over 10 cm apart (5 cm from the third iteration) left out. The correction
// is kept when it stays within max_refine_deg and max_refine_m and raises the share of points
// within 5 cm of the mesh; otherwise the registered pose stands (docs/MVC.md, "Depth").
MvcPose RefinePoseByDepth(const RaycastScene& scene, const Mesh& mesh, const Pose& registered,
                          const std::vector<Eigen::Vector3f>& points, const MvcOptions& options);

}  // namespace sg3d
