# FindCHOLMOD.cmake: CHOLMOD (SuiteSparse's sparse Cholesky) as Debian 12's libsuitesparse-dev ships it, which
# has no CMake package of its own, with OpenBLAS behind it (libopenblas-dev).
#   CHOLMOD_FOUND, CHOLMOD_INCLUDE_DIR, CHOLMOD_LIBRARY and the imported target CHOLMOD::CHOLMOD.
# The shared libcholmod pulls in AMD, COLAMD, CAMD, CCOLAMD, METIS, LAPACK and BLAS itself (its DT_NEEDED);
# the target adds libsuitesparseconfig and OpenBLAS, which otfluid calls directly: it pins OpenBLAS to one
# thread, because its results change with the thread count (docs/design.md, "Newton linear solver").
# Installed beside otfluidConfig.cmake, so that find_package(otfluid) finds CHOLMOD the same way.
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
find_library(CHOLMOD_LIBRARY cholmod)
find_library(CHOLMOD_SUITESPARSECONFIG_LIBRARY suitesparseconfig)
find_library(CHOLMOD_OPENBLAS_LIBRARY openblas)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(CHOLMOD
  REQUIRED_VARS CHOLMOD_LIBRARY CHOLMOD_INCLUDE_DIR CHOLMOD_SUITESPARSECONFIG_LIBRARY CHOLMOD_OPENBLAS_LIBRARY)
if(CHOLMOD_FOUND AND NOT TARGET CHOLMOD::CHOLMOD)
  add_library(CHOLMOD::CHOLMOD UNKNOWN IMPORTED)
  set_target_properties(CHOLMOD::CHOLMOD PROPERTIES
    IMPORTED_LOCATION "${CHOLMOD_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${CHOLMOD_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES "${CHOLMOD_SUITESPARSECONFIG_LIBRARY};${CHOLMOD_OPENBLAS_LIBRARY}")
endif()
mark_as_advanced(CHOLMOD_INCLUDE_DIR CHOLMOD_LIBRARY CHOLMOD_SUITESPARSECONFIG_LIBRARY CHOLMOD_OPENBLAS_LIBRARY)
