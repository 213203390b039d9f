# Finds every library the build needs, from the per-library lists shared with the installed package config.
include_guard(GLOBAL)
macro(otfluid_find_dependency)
  find_package(${ARGN} REQUIRED)
endmacro()
# The optional solvers (docs/design.md, "Optional solvers"): each option is ON by default where its package
# is found and OFF otherwise; the package is looked for only while the option is unset. ON without the
# package stops the configuration (find_package REQUIRED below).
if(NOT DEFINED OTFLUID_WITH_CHOLMOD)
  find_package(CHOLMOD QUIET)
endif()
option(OTFLUID_WITH_CHOLMOD
  "Newton's linear solver cholmod (CHOLMOD with OpenBLAS and METIS: libsuitesparse-dev, libopenblas-dev)"
  ${CHOLMOD_FOUND})
if(NOT DEFINED OTFLUID_WITH_HYPRE)
  find_package(HYPRE QUIET)
endif()
option(OTFLUID_WITH_HYPRE "Newton's linear solver boomeramg (Hypre's BoomerAMG with OpenMPI: libhypre-dev)"
  ${HYPRE_FOUND})
message(STATUS "otfluid: linear solver cholmod ${OTFLUID_WITH_CHOLMOD} (OTFLUID_WITH_CHOLMOD), "
               "boomeramg ${OTFLUID_WITH_HYPRE} (OTFLUID_WITH_HYPRE)")
include("${CMAKE_CURRENT_LIST_DIR}/otfluidCoreDependencies.cmake")
include("${CMAKE_CURRENT_LIST_DIR}/otfluidIoDependencies.cmake")
if(TARGET NLopt::nlopt)
  set(OTFLUID_NLOPT_TARGET NLopt::nlopt)
else()
  set(OTFLUID_NLOPT_TARGET NLopt::nlopt_cxx)
endif()
