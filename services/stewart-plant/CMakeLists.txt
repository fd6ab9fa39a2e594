add_executable(stewart-plant main.cc plant_node.cc plant_topics.cc safety_events.cc udp_drive_backend.cc)
target_link_libraries(stewart-plant PRIVATE stewart_service stewart_dds stewart_security stewart_sim stewart_util stewart_drive)
stewart_set_warnings(stewart-plant)
