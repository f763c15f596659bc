add_library(sg3d_plot STATIC plot.cc check.cc)
target_link_libraries(sg3d_plot PUBLIC sg3d_rooms sg3d_db sg3d_geometry
                      PRIVATE sg3d_framing sg3d_raycast sg3d_scan opencv_core opencv_imgproc
                              opencv_imgcodecs nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_plot HEADER plot_sql FILES plot.sql)
