# The benchmarks (docs/benchmarks.md; run them all with benchmarks/run_benchmarks.sh):
#   otfluid-bench-diagram   Google Benchmark: one power diagram, CGAL against the clipper baseline and
#                           against a bare CGAL insertion of the same points
#   otfluid-bench-solvers   a plain program writing CSV: solver error against evaluations and time, the
#                           performance goals, and warm-started solves inside a dam-break simulation
# They share the tests' reproducible inputs (tests/support.hpp).
find_package(CLI11 2 REQUIRED)
find_package(benchmark QUIET)

if(benchmark_FOUND)
  add_executable(otfluid-bench-diagram bench_diagram.cpp)
  # CGAL directly too: the cgal_insert_only case times CGAL's own insertion, the floor of the CGAL backend.
  target_link_libraries(otfluid-bench-diagram PRIVATE otfluid::otfluid benchmark::benchmark CGAL::CGAL)
  target_include_directories(otfluid-bench-diagram PRIVATE "${PROJECT_SOURCE_DIR}/tests")
  otfluid_set_warnings(otfluid-bench-diagram)
else()
  message(STATUS "Google Benchmark not found: otfluid-bench-diagram is not built")
endif()

add_executable(otfluid-bench-solvers bench_solvers.cpp)
target_link_libraries(otfluid-bench-solvers PRIVATE otfluid::otfluid CLI11::CLI11)
target_include_directories(otfluid-bench-solvers PRIVATE "${PROJECT_SOURCE_DIR}/tests")
otfluid_set_warnings(otfluid-bench-solvers)
