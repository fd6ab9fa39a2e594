add_executable(stewart-controller main.cc controller_node.cc)
target_link_libraries(stewart-controller PRIVATE stewart_service stewart_dds stewart_sim)
stewart_set_warnings(stewart-controller)
