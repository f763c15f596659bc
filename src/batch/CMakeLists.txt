add_library(sg3d_batch STATIC batch.cc)
target_link_libraries(sg3d_batch PUBLIC sg3d_pipeline sg3d_db PRIVATE sg3d_util
                      nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_batch HEADER batch_sql FILES batch.sql)
