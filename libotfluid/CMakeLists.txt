# libotfluid: two static libraries, layer on layer, and the umbrella target that links both.
#   otfluid::core  geometry -> power diagram -> OT solver -> stepper   (CGAL, Eigen, NLopt, OpenMP; optional:
#                  CHOLMOD + OpenBLAS, Hypre + MPI)
#   otfluid::io    scenes, CSV, state dumps, pictures                  (toml++, libpng, giflib; needs core)
#   otfluid::otfluid = core + io
# Public headers carry no dependency's type; the dependencies are PRIVATE and CGAL is compiled in one
# translation unit (core/src/power_diagram_cgal.cpp).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

# Installs one library with its headers and its own export file (otfluid<Name>Targets.cmake).
function(otfluid_install_library target export_name include_dir)
  install(TARGETS ${target} EXPORT otfluid${export_name}Targets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
          LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
          INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  install(DIRECTORY "${include_dir}/otfluid" DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
  install(EXPORT otfluid${export_name}Targets NAMESPACE otfluid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
endfunction()

add_subdirectory(core)
add_subdirectory(io)
set(OTFLUID_HAS_OPENMP ${OTFLUID_HAS_OPENMP} PARENT_SCOPE)

add_library(otfluid INTERFACE)
add_library(otfluid::otfluid ALIAS otfluid)
target_link_libraries(otfluid INTERFACE otfluid::core otfluid::io)
install(TARGETS otfluid EXPORT otfluidTargets)
install(EXPORT otfluidTargets NAMESPACE otfluid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)

configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/otfluidConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfig.cmake" INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/otfluidConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
# The find modules of the optional solvers go only with a build that has them.
set(package_files "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfigVersion.cmake"
                  "${PROJECT_SOURCE_DIR}/cmake/otfluidCoreDependencies.cmake"
                  "${PROJECT_SOURCE_DIR}/cmake/otfluidIoDependencies.cmake")
if(OTFLUID_WITH_CHOLMOD)
  list(APPEND package_files "${PROJECT_SOURCE_DIR}/cmake/FindCHOLMOD.cmake")
endif()
if(OTFLUID_WITH_HYPRE)
  list(APPEND package_files "${PROJECT_SOURCE_DIR}/cmake/FindHYPRE.cmake")
endif()
install(FILES ${package_files} DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
