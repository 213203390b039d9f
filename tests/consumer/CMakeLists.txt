# A minimal project that uses an installed otfluid the way a user would: find_package in config mode and
# link the exported targets. Built and run by run_consumer_test.cmake (the install_and_find_package test),
# once with the whole package and once with -DCONSUMER_COMPONENTS=core, which must not need (nor look for)
# the io library's dependencies, nor an optional solver's that the install was built without.
cmake_minimum_required(VERSION 3.20)
project(otfluid_consumer LANGUAGES CXX)

set(CONSUMER_COMPONENTS "" CACHE STRING "otfluid components to ask for; empty: the whole package")
if(CONSUMER_COMPONENTS)
  find_package(otfluid CONFIG REQUIRED COMPONENTS ${CONSUMER_COMPONENTS})
  foreach(io_dependency IN ITEMS PNG::PNG GIF::GIF tomlplusplus::tomlplusplus otfluid::io otfluid::otfluid)
    if(TARGET ${io_dependency})
      message(FATAL_ERROR "find_package(otfluid COMPONENTS core) defined ${io_dependency}: the core must not need it")
    endif()
  endforeach()
  # Nor the optional solvers' packages, unless this otfluid was built with them.
  foreach(optional IN ITEMS CHOLMOD HYPRE)
    if(NOT OTFLUID_WITH_${optional} AND TARGET ${optional}::${optional})
      message(FATAL_ERROR "otfluid was built without ${optional}, but find_package(otfluid) defined ${optional}::${optional}")
    endif()
  endforeach()
  if(NOT OTFLUID_WITH_HYPRE AND TARGET MPI::MPI_CXX)
    message(FATAL_ERROR "otfluid was built without Hypre, but find_package(otfluid) looked for MPI")
  endif()
  add_executable(consumer main_core.cpp)
  target_link_libraries(consumer PRIVATE otfluid::core)
else()
  find_package(otfluid CONFIG REQUIRED)
  add_executable(consumer main.cpp)
  target_link_libraries(consumer PRIVATE otfluid::otfluid)
endif()
# One place for the executable whatever the generator ($<0:> stops multi-config generators from adding
# a per-configuration subfolder), so the driver script can find it.
set_target_properties(consumer PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin$<0:>")
