# The README's first programs, compiled and run by the test suite so they cannot rot.
foreach(example first_diagram first_simulation)
  add_executable(otfluid-example-${example} ${example}.cpp)
  target_link_libraries(otfluid-example-${example} PRIVATE otfluid::otfluid)
  target_compile_options(otfluid-example-${example} PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
  if(OTFLUID_BUILD_TESTS)
    add_test(NAME example_${example} COMMAND otfluid-example-${example})
  endif()
endforeach()
