add_library(sg3d_db STATIC database.cc migrations.cc stage_scope.cc mesh_store.cc info.cc table_text.cc bulk_insert.cc
            readers.cc)
target_link_libraries(sg3d_db PUBLIC sg3d_geometry sg3d_util PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_db HEADER migrations_sql
  FILES ${PROJECT_SOURCE_DIR}/migrations/0001_initial.sql
  ${PROJECT_SOURCE_DIR}/migrations/0002_graph.sql
  ${PROJECT_SOURCE_DIR}/migrations/0003_identity.sql
  ${PROJECT_SOURCE_DIR}/migrations/0004_stage_history.sql
  ${PROJECT_SOURCE_DIR}/migrations/0005_object_evidence.sql
  ${PROJECT_SOURCE_DIR}/migrations/0006_dataset_sources.sql
  ${PROJECT_SOURCE_DIR}/migrations/0007_review.sql 
  ${PROJECT_SOURCE_DIR}/migrations/0008_merge.sql
  ${PROJECT_SOURCE_DIR}/migrations/0009_object_relation.sql
  ${PROJECT_SOURCE_DIR}/migrations/0010_support_and_boxes.sql
  ${PROJECT_SOURCE_DIR}/migrations/0011_pinhole_cameras.sql
  ${PROJECT_SOURCE_DIR}/migrations/0012_face_structure.sql
  ${PROJECT_SOURCE_DIR}/migrations/0013_object_reshape.sql
  ${PROJECT_SOURCE_DIR}/migrations/0014_depth_images.sql ${PROJECT_SOURCE_DIR}/schema/schema.sql)
sg3d_embed_sql(TARGET sg3d_db HEADER db_sql FILES db.sql)
sg3d_embed_sql(TARGET sg3d_db HEADER readers_sql FILES readers.sql)

# The connection and the readers the query layer needs, compiled once more against the host's
# API table (sqlite3ext.h) for the loadable module (query/CMakeLists.txt).
add_library(sg3d_db_ext OBJECT database.cc migrations.cc mesh_store.cc readers.cc bulk_insert.cc)
target_compile_definitions(sg3d_db_ext PRIVATE SG3D_SQLITE_EXTENSION)
target_include_directories(sg3d_db_ext PRIVATE ${SQLite3_INCLUDE_DIRS} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(sg3d_db_ext PRIVATE sg3d_geometry sg3d_util)
add_dependencies(sg3d_db_ext sg3d_db)  # its generated SQL headers
