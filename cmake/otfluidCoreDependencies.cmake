# What otfluid::core (geometry, power diagrams, OT solvers, stepper) needs. Read by the build and, installed
# beside otfluidConfig.cmake, by consumers: otfluid_find_dependency is find_package(... REQUIRED) in the
# build and find_dependency in the package config, so the two lists can never disagree.
set(CGAL_DO_NOT_WARN_ABOUT_CMAKE_BUILD_TYPE TRUE)
otfluid_find_dependency(CGAL 5.5)
otfluid_find_dependency(Eigen3 3.3 NO_MODULE)
otfluid_find_dependency(NLopt 2.7 CONFIG)
otfluid_find_dependency(Threads)
# Newton's optional linear solvers, only those built in (OTFLUID_WITH_CHOLMOD, OTFLUID_WITH_HYPRE: decided in
# otfluidDependencies.cmake for the build, recorded in the package config for consumers): CHOLMOD (with
# OpenBLAS and METIS) and Hypre's BoomerAMG (with MPI). Debian ships no CMake package for either: the find
# modules beside this file (cmake/ in the source tree, installed beside the package config when needed).
set(_otfluid_saved_module_path "${CMAKE_MODULE_PATH}")
list(PREPEND CMAKE_MODULE_PATH "${CMAKE_CURRENT_LIST_DIR}")
if(OTFLUID_WITH_CHOLMOD)
  otfluid_find_dependency(CHOLMOD)
endif()
if(OTFLUID_WITH_HYPRE)
  otfluid_find_dependency(HYPRE)
endif()
set(CMAKE_MODULE_PATH "${_otfluid_saved_module_path}")
unset(_otfluid_saved_module_path)
if(OTFLUID_USE_OPENMP)
  otfluid_find_dependency(OpenMP COMPONENTS CXX)
endif()
