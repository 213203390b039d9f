# The test suite: one Catch2 executable (every tests/test_*.cpp, one per public header, plus test_cli.cpp for
# otfluid-run and test_docs.cpp for the docs), each TEST_CASE registered with CTest, plus the install +
# find_package consumer test.
find_package(Catch2 2.13 REQUIRED)
include(Catch)

file(GLOB OTFLUID_TEST_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp")
add_executable(otfluid-tests main.cpp ${OTFLUID_TEST_SOURCES})
target_link_libraries(otfluid-tests PRIVATE otfluid::otfluid Catch2::Catch2 PNG::PNG GIF::GIF)
# test_cli.cpp checks the app's table of flags against the scene schema.
target_include_directories(otfluid-tests PRIVATE "${PROJECT_SOURCE_DIR}/apps/otfluid-run")
# test_power_filter.cpp checks the CGAL backend's filtered power test against CGAL's own.
target_include_directories(otfluid-tests PRIVATE "${PROJECT_SOURCE_DIR}/libotfluid/core/src")
target_link_libraries(otfluid-tests PRIVATE CGAL::CGAL)
otfluid_set_warnings(otfluid-tests)
target_compile_definitions(otfluid-tests PRIVATE
  OTFLUID_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  OTFLUID_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp"
  $<$<TARGET_EXISTS:otfluid-run>:OTFLUID_RUN_EXE="$<TARGET_FILE:otfluid-run>">)
if(TARGET otfluid-run)
  add_dependencies(otfluid-tests otfluid-run)
endif()
# --warn NoTests: an entry whose spec matches no case fails (exit 2) instead of passing with nothing run.
catch_discover_tests(otfluid-tests EXTRA_ARGS --warn NoTests PROPERTIES TIMEOUT 600)

# Two tiers: `ctest -L fast` for a contributor's edit-test loop (under 30 s on two cores), `-L slow` the
# cases of tests/slow_tests.txt (how they were measured is written there) and the long tests below, and
# plain ctest everything (CI, cmake/setup.sh test). The Catch2 cases get their label after discovery,
# from the generated label_tests.cmake.
set(OTFLUID_SLOW_TESTS "${CMAKE_CURRENT_SOURCE_DIR}/slow_tests.txt")
configure_file(cmake/label_tests.cmake.in "${CMAKE_CURRENT_BINARY_DIR}/label_tests.cmake" @ONLY)
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${CMAKE_CURRENT_BINARY_DIR}/label_tests.cmake")
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${OTFLUID_SLOW_TESTS}")

# The guard on the names themselves (tests/cmake/check_test_names.cmake): none holds ';', each runs exactly
# one case, and slow_tests.txt names only cases that exist.
add_test(NAME catch_test_names
  COMMAND ${CMAKE_COMMAND} -DTEST_EXECUTABLE=$<TARGET_FILE:otfluid-tests> -DSLOW_TESTS=${OTFLUID_SLOW_TESTS}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/check_test_names.cmake)
set_tests_properties(catch_test_names PROPERTIES TIMEOUT 300 LABELS fast)

# Install into a temporary prefix, then configure and build tiny consumers with find_package(otfluid): one
# of the whole package, one of COMPONENTS core only. (Not in a sanitizer build: its libraries need the
# sanitizer runtimes, which a consumer does not link.)
if(NOT OTFLUID_SANITIZE)
  add_test(NAME install_and_find_package
    COMMAND ${CMAKE_COMMAND}
      -DOTFLUID_BUILD_DIR=${PROJECT_BINARY_DIR}
      -DOTFLUID_WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
      -DCONSUMER_SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
      -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
  set_tests_properties(install_and_find_package PROPERTIES TIMEOUT 900 LABELS slow)
endif()

# A short run of each libFuzzer target (fuzz/run_fuzzers.sh: its own clang build under this build tree,
# then 15 s per target on the seed corpus); skipped (exit 77) where clang++ or libFuzzer is missing. It
# takes both processors, so ctest runs it alone.
if(NOT OTFLUID_SANITIZE AND NOT OTFLUID_FUZZ)
  add_test(NAME fuzz_smoke
    COMMAND bash ${PROJECT_SOURCE_DIR}/fuzz/run_fuzzers.sh --seconds 15 --build ${PROJECT_BINARY_DIR}/fuzz)
  set_tests_properties(fuzz_smoke PROPERTIES TIMEOUT 1800 SKIP_RETURN_CODE 77 PROCESSORS 2 LABELS "fuzz;slow")
endif()

# otfluid-run's ParaView output read back against the VTK XML format (tests/python/read_vtk.py).
if(TARGET otfluid-run)
  add_test(NAME vtk_files_read_back
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/python/check_vtk.sh" "$<TARGET_FILE:otfluid-run>"
            "${CMAKE_CURRENT_BINARY_DIR}/tmp/vtk-read-back")
  set_tests_properties(vtk_files_read_back PROPERTIES TIMEOUT 600 LABELS fast)

  # docs/tutorial.md's commands, run as written (tests/docs/run_tutorial.sh).
  add_test(NAME tutorial_commands_run_as_written
    COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/docs/run_tutorial.sh" "${PROJECT_SOURCE_DIR}/docs/tutorial.md"
            "$<TARGET_FILE:otfluid-run>" "${CMAKE_CURRENT_BINARY_DIR}/tmp/tutorial")
  set_tests_properties(tutorial_commands_run_as_written PROPERTIES TIMEOUT 600 LABELS fast)
endif()
