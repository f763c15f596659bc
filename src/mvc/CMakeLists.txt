add_library(sg3d_mvc STATIC mvc.cc mvc_stage.cc)
target_link_libraries(sg3d_mvc PUBLIC sg3d_edits sg3d_framing sg3d_raycast sg3d_db sg3d_geometry
                      PRIVATE TBB::tbb nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_mvc HEADER mvc_sql FILES mvc.sql)
