include(GoogleTest)

# Helpers shared by the tests: temporary folders, running the CLI, small meshes.
add_library(sg3d_test_support STATIC test_support.cc)
target_link_libraries(sg3d_test_support PUBLIC sg3d_geometry GTest::gtest nlohmann_json::nlohmann_json)
target_include_directories(sg3d_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(sg3d_test_support PUBLIC
  SG3D_BINARY="$<TARGET_FILE:sg3d>" SG3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(sg3d_test_support sg3d)

function(sg3d_test name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE sg3d_test_support GTest::gtest_main ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

sg3d_test(util_test sg3d_util)
sg3d_test(camera_test sg3d_geometry)
sg3d_test(raycast_test sg3d_raycast)
sg3d_test(db_test sg3d_db SQLite::SQLite3)
sg3d_test(mesh_io_test sg3d_scan)
sg3d_test(ingest_test sg3d_scan sg3d_synth)
sg3d_test(synth_test sg3d_synth sg3d_raycast sg3d_db)
sg3d_test(cli_test sg3d_db)
sg3d_test(framing_test sg3d_framing)
sg3d_test(aggregate_test sg3d_aggregate sg3d_framing)
sg3d_test(pipeline_test sg3d_pipeline sg3d_synth)
sg3d_test(build_cli_test sg3d_db)
