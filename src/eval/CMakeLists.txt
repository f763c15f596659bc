add_library(sg3d_eval STATIC coco_eval.cc eval.cc truth.cc)
target_link_libraries(sg3d_eval PUBLIC sg3d_pipeline sg3d_db sg3d_raycast sg3d_scan
                      PRIVATE nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_eval HEADER eval_sql FILES eval.sql)
sg3d_embed_sql(TARGET sg3d_eval HEADER truth_sql FILES truth.sql)
