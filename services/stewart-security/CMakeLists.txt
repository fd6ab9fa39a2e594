add_executable(stewart-security main.cc)
target_link_libraries(stewart-security PRIVATE stewart_security stewart_config CLI11::CLI11)
stewart_set_warnings(stewart-security)
