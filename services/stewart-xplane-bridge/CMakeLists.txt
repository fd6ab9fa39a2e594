add_executable(stewart-xplane-bridge main.cc)
target_link_libraries(stewart-xplane-bridge PRIVATE stewart_service stewart_dds stewart_security stewart_xplane
                                                    stewart_util)
stewart_set_warnings(stewart-xplane-bridge)
