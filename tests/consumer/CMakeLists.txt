# A minimal project that uses an installed otfluid the way a user would: find_package in config mode and
# link the exported target. Built and run by run_consumer_test.cmake (the install_and_find_package test).
cmake_minimum_required(VERSION 3.20)
project(otfluid_consumer LANGUAGES CXX)

find_package(otfluid CONFIG REQUIRED)

add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE otfluid::otfluid)
# One place for the executable whatever the generator ($<0:> stops multi-config generators from adding
# a per-configuration subfolder), so the driver script can find it.
set_target_properties(consumer PROPERTIES RUNTIME_OUTPUT_DIRECTORY "${CMAKE_BINARY_DIR}/bin$<0:>")
