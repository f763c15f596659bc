add_library(sg3d_relations STATIC relations_stage.cc)
target_link_libraries(sg3d_relations PUBLIC sg3d_attributes sg3d_db
                      PRIVATE TBB::tbb nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_relations HEADER relations_sql FILES relations.sql)
