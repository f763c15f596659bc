// Stage 5, project (docs/MVC.md): the aggregate stage's panorama instances become 3D objects
// (`object`, `face_segment`) and back-projected `pano_instance` rows of stage 'project'.
#pragma once

#include "db/stage_scope.h"
#include "mvc/mvc.h"

namespace sg3d {

struct ProjectOptions {
  MvcOptions mvc;
  void Check() const { mvc.Check(); }
  std::string ToJson() const { return mvc.ToJson(); }
  static ProjectOptions FromJson(const std::string& text) { return {MvcOptions::FromJson(text)}; }
};

struct ProjectResult {
  size_t panoramas = 0, objects = 0, instances = 0, faces = 0;
  size_t rejected = 0, refined_poses = 0;  // object_candidate and camera_pose_refined rows
  size_t carried = 0;  // new objects that took an earlier one's verdict or hand-set class
  size_t merges = 0;   // people's merges made again on the new objects (edits/merge.h)
  size_t splits = 0;   // people's splits made again (edits/split.h)
  size_t masks = 0;    // people's drawn masks made again (edits/reshape.h)
  size_t structure_faces = 0;  // face_structure rows written: walls, floors, ceilings
};

// Replaces earlier automatic objects, project instances and structure classes inside `scope`.
ProjectResult RunProject(db::StageScope& scope, const ProjectOptions& options);

}  // namespace sg3d
