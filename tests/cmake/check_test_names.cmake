# The catch_test_names test (cmake -P): every TEST_CASE of a Catch2 binary must be one CTest entry that runs
# exactly that case. catch_discover_tests makes one entry per listed name and passes the name back as the
# test spec; a name with ';' becomes two entries (CMake's list separator) whose specs match nothing, and a
# name that Catch2 parses as a pattern could run another case or none. So: no name holds ';', and each
# name, escaped as catch_discover_tests escapes it, lists exactly one case.
# Inputs: TEST_EXECUTABLE (the Catch2 binary), SLOW_TESTS (optional: tests/slow_tests.txt, whose names
# must all exist, so that a renamed slow test does not fall silently into the fast tier).
cmake_minimum_required(VERSION 3.20)
if(NOT EXISTS "${TEST_EXECUTABLE}")
  message(FATAL_ERROR "check_test_names.cmake: -DTEST_EXECUTABLE=${TEST_EXECUTABLE} does not exist")
endif()
execute_process(COMMAND "${TEST_EXECUTABLE}" --list-test-names-only
                OUTPUT_VARIABLE listing RESULT_VARIABLE count)
if(count LESS 1)
  message(FATAL_ERROR "${TEST_EXECUTABLE} lists no test case (exit ${count})")
endif()
# Before the listing becomes a CMake list, which would split such names.
string(REPLACE ";" "<semicolon>" marked "${listing}")
string(REGEX MATCHALL "[^\n]*<semicolon>[^\n]*" with_semicolon "${marked}")
if(with_semicolon)
  list(JOIN with_semicolon "\n  " with_semicolon)
  string(REPLACE "<semicolon>" ";" with_semicolon "${with_semicolon}")
  message(FATAL_ERROR "test names must not contain ';' (CTest would split each into entries that run "
                      "nothing):\n  ${with_semicolon}")
endif()
string(REGEX REPLACE "\n$" "" listing "${listing}")
string(REPLACE "\n" ";" names "${listing}")
set(bad "")
foreach(name IN LISTS names)
  set(spec "${name}")
  foreach(char , [ ])   # as CatchAddTests.cmake does
    string(REPLACE "${char}" "\\${char}" spec "${spec}")
  endforeach()
  execute_process(COMMAND "${TEST_EXECUTABLE}" "${spec}" --list-test-names-only
                  OUTPUT_QUIET RESULT_VARIABLE matched)
  if(NOT matched EQUAL 1)
    string(APPEND bad "\n  \"${name}\" runs ${matched} cases")
  endif()
endforeach()
if(bad)
  message(FATAL_ERROR "each test name must run exactly one case as a CTest entry:${bad}")
endif()
list(LENGTH names total)
if(SLOW_TESTS)
  file(STRINGS "${SLOW_TESTS}" slow ENCODING UTF-8 REGEX "^[^#]")
  foreach(name IN LISTS slow)
    if(NOT name IN_LIST names)
      string(APPEND bad "\n  \"${name}\"")
    endif()
  endforeach()
  if(bad)
    message(FATAL_ERROR "${SLOW_TESTS} names tests that do not exist:${bad}")
  endif()
endif()
message(STATUS "${total} test names, each runs exactly one case")
