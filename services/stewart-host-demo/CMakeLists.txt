add_executable(stewart-host-demo main.cc)
target_link_libraries(stewart-host-demo PRIVATE stewart_service stewart_dds stewart_security stewart_cueing)
stewart_set_warnings(stewart-host-demo)
