add_subdirectory(difference)
add_subdirectory(linear)
