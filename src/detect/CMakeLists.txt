add_library(sg3d_detect STATIC tfjs_graph.cc oracle_detector.cc import_detector.cc centernet.cc
                               centernet_xnnpack.cc centernet_detector.cc detect_stage.cc
                               frame_export.cc)
# XNNPACK and its thread pool from Debian (libxnnpack-dev, libpthreadpool-dev): no CMake config,
# plain libraries.
find_library(SG3D_XNNPACK XNNPACK REQUIRED)
find_library(SG3D_PTHREADPOOL pthreadpool REQUIRED)
target_link_libraries(sg3d_detect PUBLIC sg3d_framing sg3d_scan sg3d_raycast sg3d_db
                      PRIVATE opencv_core opencv_imgproc opencv_dnn TBB::tbb
                              nlohmann_json::nlohmann_json ${SG3D_XNNPACK} ${SG3D_PTHREADPOOL})
sg3d_embed_sql(TARGET sg3d_detect HEADER detect_sql FILES detect.sql)
