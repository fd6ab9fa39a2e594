add_executable(stewart-drive-sim main.cc)
target_link_libraries(stewart-drive-sim PRIVATE stewart_service stewart_drive stewart_util)
stewart_set_warnings(stewart-drive-sim)
