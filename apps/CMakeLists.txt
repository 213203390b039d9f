add_subdirectory(otfluid-run)
add_subdirectory(otfluid-validate)
add_subdirectory(examples)

# What a user needs beside the binaries (docs/cli.md, "Installed files"): the docs, the example scenes (the
# presets' files and scenes/sites.csv) and the example programs, as sources.
install(DIRECTORY "${PROJECT_SOURCE_DIR}/docs/" DESTINATION "${CMAKE_INSTALL_DOCDIR}" FILES_MATCHING PATTERN "*.md" PATTERN "*.png")
install(FILES "${PROJECT_SOURCE_DIR}/README.md" DESTINATION "${CMAKE_INSTALL_DOCDIR}")
install(DIRECTORY "${PROJECT_SOURCE_DIR}/scenes/" DESTINATION "${CMAKE_INSTALL_DATADIR}/otfluid/scenes")
install(FILES examples/first_diagram.cpp examples/first_simulation.cpp examples/obstacle_and_probes.cpp
        DESTINATION "${CMAKE_INSTALL_DATADIR}/otfluid/examples")
