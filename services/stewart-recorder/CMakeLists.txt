add_executable(stewart-recorder main.cc recorder_node.cc)
target_link_libraries(stewart-recorder PRIVATE stewart_service stewart_dds stewart_dds_proto
                                               stewart_security stewart_mcap stewart_proto stewart_util)
stewart_set_warnings(stewart-recorder)
