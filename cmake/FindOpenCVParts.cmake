# OpenCV from Debian's narrow packages (libopencv-core-dev, -imgproc-dev, -imgcodecs-dev,
# -dnn-dev): they ship headers and libraries but not OpenCVConfig.cmake, which only
# libopencv-dev carries. Use the config when present, else find the parts by hand.
# Defines imported targets opencv_core, opencv_imgproc, opencv_imgcodecs, opencv_dnn.
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs dnn)
if(OpenCV_FOUND)
  return()
endif()
find_path(SG3D_OPENCV_INCLUDE opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
foreach(part core imgproc imgcodecs dnn)
  find_library(SG3D_OPENCV_${part} opencv_${part} REQUIRED)
  add_library(opencv_${part} SHARED IMPORTED)
  set_target_properties(opencv_${part} PROPERTIES
    IMPORTED_LOCATION ${SG3D_OPENCV_${part}}
    INTERFACE_INCLUDE_DIRECTORIES ${SG3D_OPENCV_INCLUDE})
endforeach()
message(STATUS "Found OpenCV parts: ${SG3D_OPENCV_INCLUDE}")
