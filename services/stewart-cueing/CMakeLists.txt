add_executable(stewart-cueing main.cc cueing_node.cc)
target_link_libraries(stewart-cueing PRIVATE stewart_service stewart_dds stewart_security stewart_cueing stewart_util)
stewart_set_warnings(stewart-cueing)
