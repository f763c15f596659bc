add_library(sg3d_framing STATIC frame_set.cc frame_sampler.cc frame_stage.cc image_choice.cc
                                  image_io.cc depth_image.cc)
target_link_libraries(sg3d_framing PUBLIC sg3d_db sg3d_geometry sg3d_raycast
                      PRIVATE sg3d_scan opencv_core opencv_imgproc opencv_imgcodecs nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_framing HEADER frame_stage_sql FILES frame_stage.sql)
