# otfluid::io: scenes (TOML, presets, initial layouts), CSV tables and state dumps, PNG frames and GIF
# animations. Built on otfluid::core.
file(GLOB OTFLUID_IO_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp")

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

add_library(otfluid_io STATIC ${OTFLUID_IO_SOURCES} "${OTFLUID_PRESETS_CPP}")
add_library(otfluid::io ALIAS otfluid_io)
set_target_properties(otfluid_io PROPERTIES EXPORT_NAME io POSITION_INDEPENDENT_CODE ON)
target_include_directories(otfluid_io
  PUBLIC "$<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>" "$<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>"
  PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/src")
target_link_libraries(otfluid_io PUBLIC otfluid::core PRIVATE PNG::PNG GIF::GIF tomlplusplus::tomlplusplus muparser::muparser)
otfluid_set_warnings(otfluid_io)
otfluid_install_library(otfluid_io Io "${CMAKE_CURRENT_SOURCE_DIR}/include")
