add_subdirectory(transcriptions/hermite_simpson)
add_subdirectory(solvers/ipopt)
add_subdirectory(initializers/linear)
add_subdirectory(initializers/default)
