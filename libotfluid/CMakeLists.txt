# libotfluid: the library. Public headers (include/otfluid) carry no CGAL, NLopt or Eigen type; those
# dependencies are PRIVATE and CGAL is compiled in one translation unit (power_diagram_cgal.cpp).
file(GLOB OTFLUID_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")

# The presets are the files under scenes/, compiled in, so the docs' example files and the built-in
# presets can never drift apart.
file(GLOB OTFLUID_PRESET_FILES CONFIGURE_DEPENDS "${PROJECT_SOURCE_DIR}/scenes/*.toml")
set(OTFLUID_PRESETS_CPP "${CMAKE_CURRENT_BINARY_DIR}/generated/presets_generated.cpp")
set(preset_entries "")
foreach(preset_file IN LISTS OTFLUID_PRESET_FILES)
  get_filename_component(preset_name "${preset_file}" NAME_WE)
  file(READ "${preset_file}" preset_text)
  string(APPEND preset_entries "    {\"${preset_name}\", R\"otfluid_toml(${preset_text})otfluid_toml\"},\n")
endforeach()
configure_file("${CMAKE_CURRENT_SOURCE_DIR}/src/presets_generated.cpp.in" "${OTFLUID_PRESETS_CPP}" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${OTFLUID_PRESET_FILES})

add_library(otfluid STATIC ${OTFLUID_SOURCES} "${OTFLUID_PRESETS_CPP}")
add_library(otfluid::otfluid ALIAS otfluid)
target_compile_features(otfluid PUBLIC cxx_std_20)
set_target_properties(otfluid PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_include_directories(otfluid
  PUBLIC
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>"
    "$<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}/generated/include>"
    "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(otfluid PRIVATE CGAL::CGAL Eigen3::Eigen ${OTFLUID_NLOPT_TARGET} PNG::PNG GIF::GIF
                                      tomlplusplus::tomlplusplus Threads::Threads)
set(OTFLUID_HAS_OPENMP 0)
if(OTFLUID_USE_OPENMP AND OpenMP_CXX_FOUND)
  target_link_libraries(otfluid PRIVATE OpenMP::OpenMP_CXX)
  set(OTFLUID_HAS_OPENMP 1)
endif()
set(OTFLUID_HAS_OPENMP ${OTFLUID_HAS_OPENMP} PARENT_SCOPE)
target_compile_options(otfluid PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic>)
# Eigen and CGAL are system headers for otfluid's purpose: their warnings are not ours.
get_target_property(eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
target_include_directories(otfluid SYSTEM PRIVATE ${eigen_includes})

configure_file("${CMAKE_CURRENT_SOURCE_DIR}/include/otfluid/version.hpp.in"
               "${CMAKE_CURRENT_BINARY_DIR}/generated/include/otfluid/version.hpp" @ONLY)

# Install: the library, its headers and a relocatable package config.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(TARGETS otfluid EXPORT otfluidTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY include/otfluid DESTINATION ${CMAKE_INSTALL_INCLUDEDIR} FILES_MATCHING PATTERN "*.hpp")
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/generated/include/otfluid/version.hpp"
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/otfluid)
install(EXPORT otfluidTargets NAMESPACE otfluid:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
configure_package_config_file("${PROJECT_SOURCE_DIR}/cmake/otfluidConfig.cmake.in"
  "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfig.cmake" INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
write_basic_package_version_file("${CMAKE_CURRENT_BINARY_DIR}/otfluidConfigVersion.cmake"
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfig.cmake" "${CMAKE_CURRENT_BINARY_DIR}/otfluidConfigVersion.cmake"
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/otfluid)
