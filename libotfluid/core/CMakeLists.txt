# otfluid::core: geometry, power diagrams (CGAL and the clipper baseline), the OT solvers (damped Newton on
# Eigen, L-BFGS on NLopt) and the header-only stepper; needs CGAL, Eigen and NLopt. Two of Newton's linear
# solvers are optional, each in its own source file behind its option (cmake/otfluidDependencies.cmake):
#   OTFLUID_WITH_CHOLMOD  linear_solver_cholmod.cpp and nested_dissection.cpp (CHOLMOD, OpenBLAS, METIS)
#   OTFLUID_WITH_HYPRE    linear_solver_boomeramg.cpp (Hypre's BoomerAMG, OpenMPI)
file(GLOB OTFLUID_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")
set(cholmod_sources "${CMAKE_CURRENT_SOURCE_DIR}/src/linear_solver_cholmod.cpp"
                    "${CMAKE_CURRENT_SOURCE_DIR}/src/nested_dissection.cpp")
set(hypre_sources "${CMAKE_CURRENT_SOURCE_DIR}/src/linear_solver_boomeramg.cpp")
list(REMOVE_ITEM OTFLUID_CORE_SOURCES ${cholmod_sources} ${hypre_sources})
if(OTFLUID_WITH_CHOLMOD)
  list(APPEND OTFLUID_CORE_SOURCES ${cholmod_sources})
endif()
if(OTFLUID_WITH_HYPRE)
  list(APPEND OTFLUID_CORE_SOURCES ${hypre_sources})
endif()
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
target_link_libraries(otfluid_core PRIVATE CGAL::CGAL Eigen3::Eigen ${OTFLUID_NLOPT_TARGET} Threads::Threads)
if(OTFLUID_WITH_CHOLMOD)
  target_link_libraries(otfluid_core PRIVATE CHOLMOD::CHOLMOD)
endif()
if(OTFLUID_WITH_HYPRE)
  target_link_libraries(otfluid_core PRIVATE HYPRE::HYPRE)
endif()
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

# 0 or 1 for build_config.hpp, whatever spelling of on/off the option was given.
foreach(option IN ITEMS CHOLMOD HYPRE)
  if(OTFLUID_WITH_${option})
    set(OTFLUID_WITH_${option}_01 1)
  else()
    set(OTFLUID_WITH_${option}_01 0)
  endif()
endforeach()
set(generated "${CMAKE_CURRENT_BINARY_DIR}/generated/include/otfluid")
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/include/otfluid/version.hpp.in" "${generated}/version.hpp" @ONLY)
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/include/otfluid/build_config.hpp.in" "${generated}/build_config.hpp" @ONLY)
otfluid_install_library(otfluid_core Core "${CMAKE_CURRENT_SOURCE_DIR}/include")
install(FILES "${generated}/version.hpp" "${generated}/build_config.hpp" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otfluid)
