cmake_minimum_required(VERSION 3.25)
project(stockline VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(STOCKLINE_WERROR "Treat warnings as errors" OFF)
option(STOCKLINE_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(STOCKLINE_BUILD_TESTS "Build the CTest suites" ON)
option(STOCKLINE_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(STOCKLINE_NATIVE "Compile dem/ for the building machine's CPU (-march=native: its SIMD width for the contact batch); turn off for a binary that must run on other CPUs" ON)

# ---- dependencies: Debian packages only (scripts/install-deps.sh installs them) ----
find_package(Boost 1.74 REQUIRED)  # header-only parts: Boost.Math
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(NLopt REQUIRED CONFIG)
find_package(Ceres 2.1 REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C CXX)
find_package(CLI11 REQUIRED CONFIG)
find_package(tomlplusplus REQUIRED CONFIG)
find_package(nlohmann_json REQUIRED CONFIG)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(MPI COMPONENTS CXX)
find_package(Threads REQUIRED)
if(STOCKLINE_BUILD_TESTS)
  find_package(GTest REQUIRED CONFIG)
endif()
if(STOCKLINE_BUILD_BENCH)
  find_package(benchmark REQUIRED CONFIG)
endif()

# HDF5's CMake module gives variables, not a target: wrap them once.
add_library(stockline_hdf5 INTERFACE)
target_include_directories(stockline_hdf5 SYSTEM INTERFACE ${HDF5_INCLUDE_DIRS})
target_link_libraries(stockline_hdf5 INTERFACE ${HDF5_CXX_LIBRARIES} ${HDF5_LIBRARIES})
target_compile_definitions(stockline_hdf5 INTERFACE ${HDF5_DEFINITIONS})
add_library(stockline::hdf5 ALIAS stockline_hdf5)

# ---- common flags for our own targets ----
add_library(stockline_warnings INTERFACE)
target_compile_options(stockline_warnings INTERFACE -Wall -Wextra -Wpedantic)
if(STOCKLINE_WERROR)
  target_compile_options(stockline_warnings INTERFACE -Werror)
endif()
if(STOCKLINE_SANITIZE)
  target_compile_options(stockline_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer)
  target_link_options(stockline_warnings INTERFACE -fsanitize=address,undefined)
endif()
# STOCKLINE_NATIVE applies to dem/ only (dem/CMakeLists.txt): its force kernel is what gains from the SIMD
# width, and Eigen under -march=native trips GCC 12's -Wmaybe-uninitialized elsewhere.
if(STOCKLINE_NATIVE)
  include(CheckCXXCompilerFlag)
  check_cxx_compiler_flag(-march=native STOCKLINE_HAVE_MARCH_NATIVE)
endif()
add_library(stockline::warnings ALIAS stockline_warnings)

# Version and git revision, recorded in every output file: core/CMakeLists.txt (cmake/write_version.cmake).

# One helper to declare a module library: stockline_module(NAME SOURCES... DEPS...)
function(stockline_module name)
  cmake_parse_arguments(M "" "" "SOURCES;DEPS" ${ARGN})
  add_library(stockline_${name} ${M_SOURCES})
  add_library(stockline::${name} ALIAS stockline_${name})
  target_include_directories(stockline_${name} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_link_libraries(stockline_${name} PUBLIC ${M_DEPS} PRIVATE stockline::warnings)
endfunction()

# Modules can be switched off (e.g. to work on one module while another does not build); the CLI then
# says plainly that the subcommand is not part of this build.
option(STOCKLINE_WITH_DEM "Build dem/ (calibrate/ uses it for the repose-test objective)" ON)
option(STOCKLINE_WITH_CALIBRATE "Build calibrate/ (without dem/ it offers only the analytic objective)" ON)
option(STOCKLINE_WITH_FIT "Build fit/" ON)
option(STOCKLINE_WITH_GROWTH "Build growth/" ON)
option(STOCKLINE_WITH_DESIGN "Build design/ (needs growth/)" ON)
set(STOCKLINE_MODULES core)
add_subdirectory(core)
foreach(m dem calibrate fit growth)
  string(TOUPPER ${m} M)
  if(STOCKLINE_WITH_${M})
    add_subdirectory(${m})
    list(APPEND STOCKLINE_MODULES ${m})
  endif()
endforeach()
if(STOCKLINE_WITH_DESIGN AND "growth" IN_LIST STOCKLINE_MODULES)
  add_subdirectory(design)
  list(APPEND STOCKLINE_MODULES design)
endif()
add_subdirectory(apps)


if(STOCKLINE_BUILD_TESTS)
  enable_testing()
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(STOCKLINE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# The Python module (python/, docs/python.md): on by default where pybind11 (Debian pybind11-dev) and the
# growth and fit modules are there. Debian's interpreter, whose packages (numpy, h5py, pytest) it uses.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 CONFIG QUIET)
include(CMakeDependentOption)
cmake_dependent_option(STOCKLINE_PYTHON "Build the stockline Python module (pybind11)" ON
                       "pybind11_FOUND;STOCKLINE_WITH_GROWTH;STOCKLINE_WITH_FIT" OFF)
if(STOCKLINE_PYTHON)
  add_subdirectory(python)
endif()
