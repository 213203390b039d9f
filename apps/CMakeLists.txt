add_subdirectory(otfluid-run)
