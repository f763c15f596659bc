// Stage 5, project (DESIGN §5.5): the aggregate stage's panorama instances become 3D objects
// (`object`, `face_segment`) and back-projected `pano_instance` rows of stage 'project'.
#pragma once

#include "db/database.h"
#include "mvc/mvc.h"

namespace sg3d {

struct ProjectResult {
  size_t panoramas = 0, objects = 0, instances = 0, faces = 0;
};

// Replaces earlier automatic objects and project instances in one transaction.
ProjectResult RunProject(db::Database& db, const MvcOptions& options);

}  // namespace sg3d
