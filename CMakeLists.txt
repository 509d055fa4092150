cmake_minimum_required(VERSION 3.20)
# C is enabled on purpose: PCL's VTK dependency needs MPI::MPI_C (platform-notes).
project(climbsim VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wpedantic)

option(CLIMB_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(CLIMB_BENCHMARKS "Build the benchmarks (tests/bench)" ON)
# libFuzzer comes with clang, and its targets are only worth running under
# the sanitizers: the fuzzers live in the clang sanitizer tree
option(CLIMB_FUZZ "Build the libFuzzer targets (tests/fuzz); needs clang and CLIMB_SANITIZE" OFF)
if(CLIMB_FUZZ AND NOT (CMAKE_CXX_COMPILER_ID STREQUAL "Clang" AND CLIMB_SANITIZE))
  message(FATAL_ERROR "CLIMB_FUZZ needs clang and CLIMB_SANITIZE=ON (the "
    "compiler is ${CMAKE_CXX_COMPILER_ID}): configure a fresh tree with "
    "CC=clang CXX=clang++ cmake -DCLIMB_SANITIZE=ON -DCLIMB_FUZZ=ON, or use "
    "./climb test --sanitize")
endif()

# gold links the test and tool binaries (PCL, VTK, OMPL, MuJoCo behind them)
# faster than the default linker; it comes with binutils
include(CheckLinkerFlag)
check_linker_flag(CXX "-fuse-ld=gold" CLIMB_HAVE_GOLD)
if(CLIMB_HAVE_GOLD)
  add_link_options(-fuse-ld=gold)
endif()
if(CLIMB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned malloc under ASan, while PCL (built
  # without it) frees with plain free: clouds allocated by one and freed by
  # the other then corrupt the heap. glibc and ASan return 16-byte aligned
  # blocks, all Eigen needs here (SSE, no AVX).
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(mujoco REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(CLI11 QUIET)
find_path(CLI11_INCLUDE_DIR CLI/CLI.hpp REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
find_library(LODEPNG_LIBRARY lodepng REQUIRED)
find_path(LODEPNG_INCLUDE_DIR lodepng.h REQUIRED)
find_package(PNG REQUIRED)
# OMPL: lowercase package, variables only (platform-notes)
find_package(ompl REQUIRED)

# the Python module climbsim (scenarios/python), when pybind11 and the
# Python headers are found; not in the sanitizer tree, whose libraries
# would need an instrumented interpreter. Debian's python3 is the one
# python3-numpy and python3-pytest serve (a PATH may put another first).
option(CLIMB_PYTHON "Build the Python module climbsim (pybind11)" ON)
set(CLIMB_BUILD_PYTHON OFF)
if(CLIMB_PYTHON AND NOT CLIMB_SANITIZE)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
  endif()
  if(Python3_FOUND AND pybind11_FOUND)
    set(CLIMB_BUILD_PYTHON ON)
    # the static module libraries are linked into the module
    set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  else()
    message(STATUS "climbsim: pybind11 or the Python 3 headers not found: "
      "the Python module is not built (Debian: pybind11-dev python3-dev)")
  endif()
endif()

enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)

add_subdirectory(models)
add_subdirectory(sim)
add_subdirectory(sensors)
add_subdirectory(tem)
add_subdirectory(planner)
add_subdirectory(scenarios)
add_subdirectory(tests)
