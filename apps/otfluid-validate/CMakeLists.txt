# otfluid-validate: the validation suite's runner (docs/validation.md, "The validation suite").
find_package(CLI11 2 REQUIRED)
file(GLOB OTFLUID_VALIDATE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/*.cpp")
add_executable(otfluid-validate ${OTFLUID_VALIDATE_SOURCES})
target_link_libraries(otfluid-validate PRIVATE otfluid::otfluid CLI11::CLI11)
otfluid_set_warnings(otfluid-validate)
# A smoke test at the smallest sizes (seconds); the full suite is apps/otfluid-validate/run_validation.sh.
if(OTFLUID_BUILD_TESTS)
  add_test(NAME validation_quick
    COMMAND otfluid-validate all --quick --out "${CMAKE_CURRENT_BINARY_DIR}/quick")
  set_tests_properties(validation_quick PROPERTIES LABELS "validation;slow" TIMEOUT 600)
endif()
