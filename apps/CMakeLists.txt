add_subdirectory(otfluid-run)
add_subdirectory(examples)
