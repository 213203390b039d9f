# libFuzzer targets (clang only, OTFLUID_FUZZ=ON; fuzz/run_fuzzers.sh configures, builds and runs them):
# the scene parser, --set overrides, CSV tables and state dumps. The libraries are built with coverage
# instrumentation (cmake/otfluidSanitize.cmake), so the fuzzer sees into the parsers.
foreach(name scene overrides csv state_dump)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_link_libraries(fuzz_${name} PRIVATE otfluid::otfluid)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  otfluid_set_warnings(fuzz_${name})
endforeach()
