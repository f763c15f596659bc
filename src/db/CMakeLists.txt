add_library(sg3d_db STATIC database.cc migrations.cc stage_run.cc mesh_store.cc info.cc edit.cc table_text.cc bulk_insert.cc)
target_link_libraries(sg3d_db PUBLIC sg3d_geometry PRIVATE SQLite::SQLite3 nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_db HEADER migrations_sql
  FILES ${PROJECT_SOURCE_DIR}/migrations/0001_initial.sql
  ${PROJECT_SOURCE_DIR}/migrations/0002_graph.sql ${PROJECT_SOURCE_DIR}/schema/schema.sql)
sg3d_embed_sql(TARGET sg3d_db HEADER db_sql FILES db.sql)
