add_library(sg3d_util STATIC error.cc checksum.cc rle.cc blob.cc time.cc)
target_include_directories(sg3d_util PUBLIC ${PROJECT_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
