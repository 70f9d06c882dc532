cmake_minimum_required(VERSION 3.25)
project(charanim VERSION 0.1.0 DESCRIPTION "Animate a character in a single still picture"
        LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(CHARANIM_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(CHARANIM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ${PROJECT_IS_TOP_LEVEL})
option(CHARANIM_BUILD_APPS "Build the charanim command-line tool" ${PROJECT_IS_TOP_LEVEL})
option(CHARANIM_BUILD_TOOLS "Build the evaluation tools under tools/" ${PROJECT_IS_TOP_LEVEL})

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(CharanimDependencies)
include(CharanimSanitizers)  # CHARANIM_SANITIZE, CHARANIM_FUZZ: before any target
include(CharanimPython)  # CHARANIM_PYTHON: pybind11, Python 3 and numpy found

add_library(charanim STATIC)
add_library(charanim::charanim ALIAS charanim)
target_compile_features(charanim PUBLIC cxx_std_20)
target_include_directories(charanim PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(charanim
  PUBLIC opencv_core opencv_imgproc Eigen3::Eigen
  PRIVATE opencv_imgcodecs opencv_photo opencv_video opencv_objdetect opencv_saliency opencv_ximgproc opencv_xphoto Ceres::ceres nlohmann_json::nlohmann_json
          GIF::GIF ZLIB::ZLIB charanim_imagequant charanim_webp charanim_maxflow dlib::dlib)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(charanim PRIVATE -Wall -Wextra -Wpedantic)
endif()
configure_file(include/charanim/version.hpp.in include/charanim/version.hpp @ONLY)

# Each stage lists its own sources (src/<stage>/CMakeLists.txt).
add_subdirectory(src)

if(CHARANIM_BUILD_APPS)
  add_subdirectory(apps/charanim)
endif()
if(CHARANIM_PYTHON_FOUND)
  add_subdirectory(python)  # the Python module, into build/python/
endif()
if(CHARANIM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CHARANIM_BUILD_BENCHMARKS)
  add_subdirectory(bench)
endif()
if(CHARANIM_BUILD_TOOLS)
  add_subdirectory(tools)
endif()
if(CHARANIM_FUZZ)
  add_subdirectory(fuzz)
endif()

include(CharanimInstall)
