cmake_minimum_required(VERSION 3.25)
project(sg3d VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

find_package(SQLite3 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(embree 3 REQUIRED)
include(cmake/FindOpenCVParts.cmake)
find_package(TBB REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(CLI11 REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

include(cmake/EmbedSql.cmake)

configure_file(cmake/version.h.in ${CMAKE_BINARY_DIR}/generated/sg3d/version.h @ONLY)

# Libraries, bottom to top (docs/ARCHITECTURE.md). Each links only what is
# below it, so CMake refuses an upward dependency.
add_subdirectory(src/util)
add_subdirectory(src/geometry)
add_subdirectory(src/raycast)
add_subdirectory(src/db)
add_subdirectory(src/scan)
add_subdirectory(src/synth)
add_subdirectory(src/framing)
add_subdirectory(src/detect)
add_subdirectory(src/aggregate)
add_subdirectory(src/pipeline)
add_subdirectory(cli)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
