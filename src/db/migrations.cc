#include "db/migrations.h"

#include "db/database.h"
#include "sg3d/version.h"
#include "sql/migrations_sql.h"

namespace sg3d::db {

const std::vector<Migration>& Migrations() {
  // Append new migrations here, with the next number; never edit a released one.
  static const std::vector<Migration> migrations = {
      {1, "initial", sql::k0001Initial},
      {2, "graph", sql::k0002Graph},
      {3, "identity", sql::k0003Identity},
      {4, "stage_history", sql::k0004StageHistory},
      {5, "object_evidence", sql::k0005ObjectEvidence},
      {6, "dataset_sources", sql::k0006DatasetSources},
      {7, "review", sql::k0007Review},
      {8, "merge", sql::k0008Merge},
      {9, "object_relation", sql::k0009ObjectRelation},
      {10, "support_and_boxes", sql::k0010SupportAndBoxes},
      {11, "pinhole_cameras", sql::k0011PinholeCameras},
      {12, "face_structure", sql::k0012FaceStructure},
      {13, "object_reshape", sql::k0013ObjectReshape},
      {14, "depth_images", sql::k0014DepthImages},
  };
  return migrations;
}

std::string_view CurrentSchemaSql() { return sql::kSchema; }

const char* SoftwareVersion() { return sg3d::kVersion; }

int LatestSchemaVersion() { return Migrations().back().version; }

}  // namespace sg3d::db
