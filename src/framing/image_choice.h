// Choosing the posed pinhole images of a walk to frame, by what they add to the coverage of the
// surfaces (docs/FRAMING.md, "Choosing images"): neighbouring frames of a 30 Hz capture see
// nearly the same surfaces, and a person who stops to look at a table gives a hundred frames of
// it where a passage gets five.
#pragma once

#include <cstddef>
#include <vector>

#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "raycast/raycast_scene.h"
#include "util/progress.h"

namespace sg3d {

struct CoverageChoice {
  // An image is chosen when at least this share of the surface it sees well is not yet seen
  // well by `views` chosen images.
  double min_new_share = 0.2;
  int views = 3;
  // Seen well: within this angle of the surface's normal. A grazing view covers nothing. At
  // 60° a table top seen standing 1.5 m away (62°) was covered by no image, and a 3 000-frame
  // walk's choice lost objects (counts F1 0.952 against 0.988 at 75°, docs/RESULTS.md).
  double max_angle_deg = 75;
  double cell_m = 0.10;     // surface patches are cells of this edge (independent of the mesh)
  int samples_across = 64;  // rays per image row and about as densely down (image-sized grid)
};

struct PosedImage {
  Pose world_from_camera;
  PinholeModel model;
};

// In the given (capture) order, whether each image is chosen: greedily, an image that sees
// enough surface that fewer than `views` chosen images see well. Only surfaces objects can be
// on count: faces where `structure` (geometry/structure.h: walls, floors, ceilings) is false.
// An image that sees no such surface well is not chosen. `progress`, if given, counts images.
std::vector<bool> ChooseByCoverage(const Mesh& mesh, const std::vector<bool>& structure,
                                   const RaycastScene& scene, const std::vector<PosedImage>& images,
                                   const CoverageChoice& choice, Progress* progress = nullptr);

}  // namespace sg3d
