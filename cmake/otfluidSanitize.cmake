# OTFLUID_SANITIZE: every target of the project built with AddressSanitizer and UndefinedBehaviorSanitizer,
# float-cast-overflow included (gcc leaves it out of -fsanitize=undefined: it caught the NaN quota cast to
# int of issue 11), stopping at the first report so that a test run fails on it. cmake/sanitize.sh builds
# and runs it (docs/validation.md, "Sanitizers and fuzzing").
include_guard(GLOBAL)
option(OTFLUID_SANITIZE "Build every target with ASan + UBSan (cmake/sanitize.sh)" OFF)
if(OTFLUID_SANITIZE)
  set(OTFLUID_SANITIZE_FLAGS -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
      -fno-omit-frame-pointer)
  add_compile_options(${OTFLUID_SANITIZE_FLAGS})
  add_link_options(${OTFLUID_SANITIZE_FLAGS})
endif()

# OTFLUID_FUZZ (clang): the libFuzzer targets of fuzz/, with every library built for coverage-guided
# fuzzing under ASan + UBSan. fuzz/run_fuzzers.sh configures such a build apart (it needs clang++).
option(OTFLUID_FUZZ "Build the libFuzzer targets in fuzz/ (clang only; fuzz/run_fuzzers.sh)" OFF)
if(OTFLUID_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "OTFLUID_FUZZ needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
