# otfluid: 2D free-surface fluids by semi-discrete optimal transport (Gallouët–Mérigot).
# Layers, each depending only on the ones before it:
#   geometry -> power diagram -> OT solver -> stepper -> scene / IO  (libotfluid)  ->  otfluid-run (apps)
cmake_minimum_required(VERSION 3.20)
project(otfluid VERSION 0.1.0 DESCRIPTION "Fluid simulation by semi-discrete optimal transport" LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(OTFLUID_BUILD_TESTS "Build the Catch2 test suite" ${PROJECT_IS_TOP_LEVEL})
option(OTFLUID_BUILD_APPS "Build otfluid-run" ${PROJECT_IS_TOP_LEVEL})
option(OTFLUID_BUILD_BENCHMARKS "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(OTFLUID_USE_OPENMP "Run per-cell loops under OpenMP" ON)

list(APPEND CMAKE_MODULE_PATH "${PROJECT_SOURCE_DIR}/cmake")
include(otfluidDependencies)

add_subdirectory(libotfluid)
if(OTFLUID_BUILD_TESTS)
  enable_testing()
endif()
if(OTFLUID_BUILD_APPS)
  add_subdirectory(apps)
endif()
if(OTFLUID_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(OTFLUID_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
