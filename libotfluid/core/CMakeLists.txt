# otfluid::core: geometry, power diagrams (CGAL and the clipper baseline), the OT solvers (damped Newton on
# Eigen, CHOLMOD or Hypre, L-BFGS on NLopt) and the header-only stepper.
file(GLOB OTFLUID_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
add_library(otfluid_core STATIC ${OTFLUID_CORE_SOURCES})
add_library(otfluid::core ALIAS otfluid_core)
set_target_properties(otfluid_core PROPERTIES EXPORT_NAME core POSITION_INDEPENDENT_CODE ON)
target_compile_features(otfluid_core PUBLIC cxx_std_20)
target_include_directories(otfluid_core
  PUBLIC
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>"
    "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(otfluid_core PRIVATE CGAL::CGAL Eigen3::Eigen ${OTFLUID_NLOPT_TARGET} Threads::Threads
                                           CHOLMOD::CHOLMOD HYPRE::HYPRE)
set(OTFLUID_HAS_OPENMP 0)
if(OTFLUID_USE_OPENMP AND OpenMP_CXX_FOUND)
  target_link_libraries(otfluid_core PRIVATE OpenMP::OpenMP_CXX)
  set(OTFLUID_HAS_OPENMP 1)
endif()
set(OTFLUID_HAS_OPENMP ${OTFLUID_HAS_OPENMP} PARENT_SCOPE)
otfluid_set_warnings(otfluid_core)
# Eigen and CGAL are system headers for otfluid's purpose: their warnings are not ours.
get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(otfluid_core SYSTEM PRIVATE ${eigen_includes})

configure_file("${CMAKE_CURRENT_SOURCE_DIR}/include/otfluid/version.hpp.in"
               "${CMAKE_CURRENT_BINARY_DIR}/generated/include/otfluid/version.hpp" @ONLY)
otfluid_install_library(otfluid_core Core "${CMAKE_CURRENT_SOURCE_DIR}/include")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/include/otfluid/version.hpp"
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otfluid)
