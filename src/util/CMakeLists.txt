add_library(sg3d_util STATIC error.cc checksum.cc rle.cc blob.cc time.cc json_fields.cc progress.cc
            file_whole.cc)
target_include_directories(sg3d_util PUBLIC ${PROJECT_SOURCE_DIR}/src ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(sg3d_util PRIVATE nlohmann_json::nlohmann_json)
