# The README's first programs and docs/tutorial.md's scene built in code, compiled and run by the test
# suite so they cannot rot; the README includes the first two verbatim (tests/test_readme.cpp checks it).
foreach(example first_diagram first_simulation obstacle_and_probes)
  add_executable(otfluid-example-${example} ${example}.cpp)
  target_link_libraries(otfluid-example-${example} PRIVATE otfluid::otfluid)
  otfluid_set_warnings(otfluid-example-${example})
  if(OTFLUID_BUILD_TESTS)
    add_test(NAME example_${example} COMMAND otfluid-example-${example})
    # The simulation runs 4 s under load (tests/slow_tests.txt says how the tiers were measured).
    if(example STREQUAL "first_simulation" OR example STREQUAL "obstacle_and_probes")
      set_tests_properties(example_${example} PROPERTIES LABELS slow)
    else()
      set_tests_properties(example_${example} PROPERTIES LABELS fast)
    endif()
  endif()
endforeach()
