# Google Benchmark programs for the hot paths. Run them with scripts/run-benchmarks (medians of
# repeated runs); figures go to docs/BENCHMARKS.md.
add_executable(raycast_bench raycast_bench.cc)
target_link_libraries(raycast_bench PRIVATE sg3d_synth sg3d_raycast sg3d_scan benchmark::benchmark)
target_include_directories(raycast_bench PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(framing_bench framing_bench.cc)
target_link_libraries(framing_bench PRIVATE sg3d_aggregate sg3d_framing TBB::tbb benchmark::benchmark)
target_include_directories(framing_bench PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(centernet_bench centernet_bench.cc)
# OpenBLAS (Debian's libopenblas-dev) only for the GEMM floor in BM_Sgemm.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OPENBLAS REQUIRED IMPORTED_TARGET openblas)
target_link_libraries(centernet_bench PRIVATE sg3d_detect sg3d_framing opencv_core
                      PkgConfig::OPENBLAS benchmark::benchmark)
target_include_directories(centernet_bench PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(mvc_bench mvc_bench.cc)
target_link_libraries(mvc_bench PRIVATE sg3d_pipeline sg3d_synth benchmark::benchmark)
target_include_directories(mvc_bench PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(graph_bench graph_bench.cc)
target_link_libraries(graph_bench PRIVATE sg3d_pipeline sg3d_synth
                      benchmark::benchmark)
target_include_directories(graph_bench PRIVATE ${PROJECT_SOURCE_DIR})

add_executable(query_bench query_bench.cc)
target_link_libraries(query_bench PRIVATE sg3d_query sg3d_synth benchmark::benchmark)
target_include_directories(query_bench PRIVATE ${PROJECT_SOURCE_DIR})

# Drawn masks cast onto the mesh against a building's truth (docs/SERVE.md): a plain program,
# one edit per true object, each rolled back.
add_executable(mask_bench mask_bench.cc)
target_link_libraries(mask_bench PRIVATE sg3d_pipeline sg3d_query sg3d_framing)
target_include_directories(mask_bench PRIVATE ${PROJECT_SOURCE_DIR})
