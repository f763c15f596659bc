# formats.cc: the dataset format table; one file per reader; layouts.cc: the layout writers.
add_library(sg3d_datasets STATIC datasets.cc formats.cc gibson.cc stanford2d3ds.cc matterport.cc
                                 zind.cc nerfstudio.cc colmap.cc scannet.cc layouts.cc ingest.cc)
target_link_libraries(sg3d_datasets PUBLIC sg3d_scan sg3d_db sg3d_geometry sg3d_util
                      PRIVATE opencv_core opencv_imgproc opencv_imgcodecs TBB::tbb
                              nlohmann_json::nlohmann_json ZLIB::ZLIB)
sg3d_embed_sql(TARGET sg3d_datasets HEADER datasets_sql FILES ingest.sql)
sg3d_embed_sql(TARGET sg3d_datasets HEADER layouts_sql FILES layouts.sql)
# The 3D Scene Graph annotation helper, run with Debian's python3-numpy (docs/DATASETS.md).
sg3d_embed_sql(TARGET sg3d_datasets HEADER datasets_scripts
               FILES ${PROJECT_SOURCE_DIR}/scripts/sg3d_npz.py)
