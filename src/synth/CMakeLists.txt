add_library(sg3d_synth STATIC builder.cc building.cc render.cc synth.cc)
target_link_libraries(sg3d_synth PUBLIC sg3d_datasets sg3d_scan sg3d_raycast
                      PRIVATE opencv_core opencv_imgproc opencv_imgcodecs TBB::tbb nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_synth HEADER synth_sql FILES synth.sql)
