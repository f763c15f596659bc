add_library(sg3d_aggregate STATIC aggregate.cc aggregate_stage.cc)
target_link_libraries(sg3d_aggregate PUBLIC sg3d_detect sg3d_framing sg3d_db
                      PRIVATE TBB::tbb nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_aggregate HEADER aggregate_sql FILES aggregate.sql)
