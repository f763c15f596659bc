# The query layer (DESIGN §7): the C++ API, and the same functions as SQL, linked into the CLI
# (sg3d_query_sql, SQLITE_CORE) and as the loadable module build/lib/sg3d.so.
add_library(sg3d_query STATIC camera_spec.cc scene_query.cc)
target_link_libraries(sg3d_query PUBLIC sg3d_raycast sg3d_db sg3d_geometry sg3d_util
                      PRIVATE nlohmann_json::nlohmann_json)
target_include_directories(sg3d_query PUBLIC ${PROJECT_SOURCE_DIR})
sg3d_embed_sql(TARGET sg3d_query HEADER query_sql FILES query.sql)

add_library(sg3d_query_sql STATIC extension.cc)
target_compile_definitions(sg3d_query_sql PRIVATE SQLITE_CORE)
target_link_libraries(sg3d_query_sql PUBLIC sg3d_query PRIVATE SQLite::SQLite3 PNG::PNG)

add_library(sg3d_extension MODULE extension.cc)
set_target_properties(sg3d_extension PROPERTIES OUTPUT_NAME sg3d PREFIX ""
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_link_libraries(sg3d_extension PRIVATE sg3d_query PNG::PNG)
target_include_directories(sg3d_extension PRIVATE ${SQLite3_INCLUDE_DIRS})
