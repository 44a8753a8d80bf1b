add_subdirectory(difference)
add_subdirectory(linear)
add_subdirectory(mlp)
