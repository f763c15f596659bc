include(GoogleTest)

# Helpers shared by the tests: temporary folders, running the CLI, small meshes, one-value
# queries, error messages.
add_library(sg3d_test_support STATIC test_support.cc)
target_link_libraries(sg3d_test_support PUBLIC sg3d_db sg3d_geometry GTest::gtest nlohmann_json::nlohmann_json)
target_include_directories(sg3d_test_support PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_definitions(sg3d_test_support PUBLIC
  SG3D_BINARY="$<TARGET_FILE:sg3d>" SG3D_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  SG3D_EXTENSION="${CMAKE_BINARY_DIR}/lib/sg3d")
add_dependencies(sg3d_test_support sg3d sg3d_extension)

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
sg3d_test(ingest_test sg3d_pipeline sg3d_synth)
sg3d_test(datasets_test sg3d_datasets sg3d_framing opencv_core opencv_imgcodecs)
sg3d_test(export_test sg3d_export sg3d_query sg3d_edits)
sg3d_test(batch_test sg3d_batch)
sg3d_test(catalog_test sg3d_catalog)
sg3d_test(serve_test sg3d_serve sg3d_query PkgConfig::HTTPLIB)
sg3d_test(merge_test sg3d_pipeline sg3d_util)
sg3d_test(synth_test sg3d_synth sg3d_raycast sg3d_db)
sg3d_test(cli_test sg3d_db)
sg3d_test(framing_test sg3d_framing)
sg3d_test(aggregate_test sg3d_aggregate sg3d_framing)
sg3d_test(pipeline_test sg3d_pipeline sg3d_synth sg3d_eval)
sg3d_test(build_cli_test sg3d_db)
sg3d_test(centernet_test sg3d_detect sg3d_raycast)
sg3d_test(mvc_test sg3d_mvc sg3d_raycast)
sg3d_test(eval_test sg3d_eval)
sg3d_test(shape_test sg3d_attributes)
sg3d_test(rooms_test sg3d_rooms)
sg3d_test(graph_test sg3d_pipeline)
sg3d_test(graph_cli_test sg3d_db)
sg3d_test(query_test sg3d_query sg3d_raycast sg3d_db)
sg3d_test(cookbook_test sg3d_pipeline)

# bench/paper-sgg's metrics and baselines against hand-computed values (numpy only).
add_test(NAME PaperSgg.Metrics
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/data/sgg_metrics_check.py)
set_tests_properties(PaperSgg.Metrics PROPERTIES PASS_REGULAR_EXPRESSION "^ok\n$")

# The fuzz targets' seed corpora (tests/fuzz/corpus), regressions included, through the same
# harnesses in every test run: one ctest per target.
function(sg3d_fuzz_seeds name)
  add_executable(${name}_seeds fuzz/${name}.cc fuzz/seed_main.cc)
  target_link_libraries(${name}_seeds PRIVATE ${ARGN})
  target_include_directories(${name}_seeds PRIVATE ${PROJECT_SOURCE_DIR})
  add_test(NAME FuzzSeeds.${name}
           COMMAND ${name}_seeds ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
endfunction()
sg3d_fuzz_seeds(ply_fuzz sg3d_scan)
sg3d_fuzz_seeds(obj_fuzz sg3d_scan)
sg3d_fuzz_seeds(rle_fuzz sg3d_util)
sg3d_fuzz_seeds(camera_fuzz sg3d_query)
sg3d_fuzz_seeds(scan_fuzz sg3d_scan)
sg3d_fuzz_seeds(room_labels_fuzz sg3d_scan)
sg3d_fuzz_seeds(import_fuzz sg3d_detect)
sg3d_fuzz_seeds(sql_functions_fuzz sg3d_query_sql)
sg3d_fuzz_seeds(dataset_fuzz sg3d_datasets sg3d_framing)
sg3d_fuzz_seeds(serve_fuzz sg3d_serve)
sg3d_test(reshape_test sg3d_pipeline sg3d_query sg3d_framing sg3d_raycast)
