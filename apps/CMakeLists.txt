add_subdirectory(otfluid-run)
add_subdirectory(otfluid-validate)
add_subdirectory(examples)
