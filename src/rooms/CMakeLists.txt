add_library(sg3d_rooms STATIC segment.cc category.cc rooms_stage.cc)
target_link_libraries(sg3d_rooms PUBLIC sg3d_edits sg3d_db sg3d_geometry
                      PRIVATE opencv_core opencv_imgproc nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_rooms HEADER rooms_sql FILES rooms.sql)
