add_subdirectory(stewart-sim)
add_subdirectory(stewart-plant)
add_subdirectory(stewart-controller)
add_subdirectory(stewart-cueing)
