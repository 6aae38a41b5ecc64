cmake_minimum_required(VERSION 3.25)
project(palpate VERSION 0.1.0 LANGUAGES CXX)

# Tissue stiffness mapping with a continuum robot's intrinsic force sensing
# (Xu & Simaan). One library per module; dependencies flow one way:
# core <- devices, storage <- mapping <- app.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PALP_BUILD_TESTS "Build the GoogleTest suites" ON)
option(PALP_BUILD_BENCH "Build the Google Benchmark target palp_bench" ON)
option(PALP_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PALP_FUZZ "Build the libFuzzer targets (needs clang)" OFF)

# Warnings as one interface target that every palpate target links.
add_library(palp_warnings INTERFACE)
target_compile_options(palp_warnings INTERFACE -Wall -Wextra -Wpedantic)

if(PALP_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(PALP_FUZZ)
  # Instrument the libraries too, so that libFuzzer sees coverage inside the parsers.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(SQLiteCpp REQUIRED)
# Only OpenCV's core, imgproc and imgcodecs are used. Debian ships OpenCVConfig.cmake
# only with the full libopencv-dev, so the three modules are found directly.
find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4 REQUIRED)
add_library(palp_opencv INTERFACE)
foreach(cv_module core imgproc imgcodecs)
  find_library(OpenCV_${cv_module}_LIBRARY opencv_${cv_module} REQUIRED)
  target_link_libraries(palp_opencv INTERFACE ${OpenCV_${cv_module}_LIBRARY})
endforeach()
target_include_directories(palp_opencv SYSTEM INTERFACE ${OpenCV_INCLUDE_DIR})
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(fmt REQUIRED)
find_package(NLopt REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(core)
add_subdirectory(devices)
add_subdirectory(storage)
add_subdirectory(mapping)
add_subdirectory(app/console)
add_subdirectory(app)

if(PALP_BUILD_TESTS OR PALP_BUILD_BENCH OR PALP_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()
