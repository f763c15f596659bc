# Debian's libhdf5-dev (serial) through pkg-config: FindHDF5 needs the C language enabled.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
# export.cc: options, the format table, the loop over views; views.cc: view specs and pixels;
# one writer per format (*_writer.cc: coco, sgg, json, sgg_coco, reltr, kins and cocoa in amodal, psg;
# export/writer.h); libhdf5 only in sgg_writer.cc, OpenCV (contours) only in amodal_writer.cc.
add_library(sg3d_export STATIC export.cc views.cc spool.cc coco_writer.cc sgg_writer.cc
                               json_writer.cc sgg_coco_writer.cc reltr_writer.cc amodal_writer.cc
                               psg_writer.cc graph_json.cc)
target_link_libraries(sg3d_export PUBLIC sg3d_query sg3d_framing sg3d_raycast sg3d_db sg3d_rooms sg3d_plot
                      PRIVATE nlohmann_json::nlohmann_json PkgConfig::HDF5 TBB::tbb opencv_core
                              opencv_imgproc)
sg3d_embed_sql(TARGET sg3d_export HEADER export_sql FILES export.sql)
