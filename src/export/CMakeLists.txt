# Debian's libhdf5-dev (serial) through pkg-config: FindHDF5 needs the C language enabled.
find_package(PkgConfig REQUIRED)
pkg_check_modules(HDF5 REQUIRED IMPORTED_TARGET hdf5)
add_library(sg3d_export STATIC export.cc)
target_link_libraries(sg3d_export PUBLIC sg3d_query sg3d_framing sg3d_raycast sg3d_db
                      PRIVATE nlohmann_json::nlohmann_json PkgConfig::HDF5 TBB::tbb)
sg3d_embed_sql(TARGET sg3d_export HEADER export_sql FILES export.sql)
