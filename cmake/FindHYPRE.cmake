# FindHYPRE.cmake: Hypre (BoomerAMG) as Debian 12's libhypre-dev ships it, which has no CMake package of its
# own: built with MPI (OpenMPI), so its headers include <mpi.h> and its users link MPI (found through
# FindMPI's CXX component, as otfluid is a C++ project; only MPI's C API is used).
#   HYPRE_FOUND, HYPRE_INCLUDE_DIR, HYPRE_LIBRARY and the imported target HYPRE::HYPRE.
# Installed beside otfluidConfig.cmake, so that find_package(otfluid) finds Hypre the same way.
find_path(HYPRE_INCLUDE_DIR HYPRE.h PATH_SUFFIXES hypre)
find_library(HYPRE_LIBRARY HYPRE)
find_package(MPI QUIET COMPONENTS CXX)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(HYPRE REQUIRED_VARS HYPRE_LIBRARY HYPRE_INCLUDE_DIR MPI_CXX_FOUND)
if(HYPRE_FOUND AND NOT TARGET HYPRE::HYPRE)
  add_library(HYPRE::HYPRE UNKNOWN IMPORTED)
  set_target_properties(HYPRE::HYPRE PROPERTIES
    IMPORTED_LOCATION "${HYPRE_LIBRARY}"
    INTERFACE_INCLUDE_DIRECTORIES "${HYPRE_INCLUDE_DIR}"
    INTERFACE_LINK_LIBRARIES MPI::MPI_CXX
    # OpenMPI's <mpi.h> would pull in its deprecated C++ bindings when included from C++: the C API is all
    # Hypre needs (MPICH spells the switch differently).
    INTERFACE_COMPILE_DEFINITIONS "OMPI_SKIP_MPICXX=1;MPICH_SKIP_MPICXX=1")
endif()
mark_as_advanced(HYPRE_INCLUDE_DIR HYPRE_LIBRARY)
