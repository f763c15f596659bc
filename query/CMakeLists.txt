# The query layer (docs/QUERY.md): the C++ API, and the same functions as SQL, linked into the
# CLI (sg3d_query_sql) and as the loadable module build/lib/sg3d.so.
set(SG3D_QUERY_SOURCES camera_spec.cc scene_query.cc)
set(SG3D_QUERY_SQL_SOURCES extension.cc visibility_table.cc occlusion_table.cc
    spatial_order_table.cc spatial_relation_table.cc amodal_mask.cc)

add_library(sg3d_query STATIC ${SG3D_QUERY_SOURCES})
target_link_libraries(sg3d_query PUBLIC sg3d_raycast sg3d_db sg3d_geometry sg3d_util
                      PRIVATE TBB::tbb nlohmann_json::nlohmann_json)
target_include_directories(sg3d_query PUBLIC ${PROJECT_SOURCE_DIR})
sg3d_embed_sql(TARGET sg3d_query HEADER query_sql FILES query.sql)

add_library(sg3d_query_sql STATIC ${SG3D_QUERY_SQL_SOURCES})
target_link_libraries(sg3d_query_sql PUBLIC sg3d_query PRIVATE SQLite::SQLite3 PNG::PNG
                      nlohmann_json::nlohmann_json)

# The module reads through the host's connection with the host's SQLite: it compiles the query
# layer and the db connection (sg3d_db_ext) against sqlite3ext.h and links no libsqlite3.
add_library(sg3d_extension MODULE ${SG3D_QUERY_SQL_SOURCES} ${SG3D_QUERY_SOURCES}
            $<TARGET_OBJECTS:sg3d_db_ext>)
set_target_properties(sg3d_extension PROPERTIES OUTPUT_NAME sg3d PREFIX ""
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
target_compile_definitions(sg3d_extension PRIVATE SG3D_SQLITE_EXTENSION)
target_link_libraries(sg3d_extension PRIVATE sg3d_raycast sg3d_geometry sg3d_util PNG::PNG
                      TBB::tbb nlohmann_json::nlohmann_json)
target_include_directories(sg3d_extension PRIVATE ${PROJECT_SOURCE_DIR} ${SQLite3_INCLUDE_DIRS}
                           ${CMAKE_BINARY_DIR}/generated)
add_dependencies(sg3d_extension sg3d_query)  # its generated query_sql.h
