# libFuzzer targets (docs/LIMITS.md "Fuzzing"), built only with -DSG3D_FUZZ=ON and clang:
#   cmake -S . -B build-fuzz -DSG3D_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++ && make fuzz
# Every library is compiled with ASan and UBSan (and libFuzzer's coverage); each target links
# libFuzzer's main. Seeds, the regressions of issue 15 among them, are in corpus/<target>/.
function(sg3d_fuzz name)
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  list(APPEND SG3D_FUZZ_TARGETS ${name})
  set(SG3D_FUZZ_TARGETS ${SG3D_FUZZ_TARGETS} PARENT_SCOPE)
endfunction()

sg3d_fuzz(ply_fuzz sg3d_scan)
sg3d_fuzz(obj_fuzz sg3d_scan)
sg3d_fuzz(rle_fuzz sg3d_util)
sg3d_fuzz(camera_fuzz sg3d_query)
sg3d_fuzz(scan_fuzz sg3d_scan)
sg3d_fuzz(room_labels_fuzz sg3d_scan)
sg3d_fuzz(import_fuzz sg3d_detect)
sg3d_fuzz(sql_functions_fuzz sg3d_query_sql)
sg3d_fuzz(dataset_fuzz sg3d_datasets sg3d_framing)
sg3d_fuzz(serve_fuzz sg3d_serve)
add_custom_target(fuzz_targets DEPENDS ${SG3D_FUZZ_TARGETS})
