add_subdirectory(stewart-sim)
