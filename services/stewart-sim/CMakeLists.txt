add_executable(stewart-sim main.cc sweep.cc)
target_link_libraries(stewart-sim PRIVATE stewart_config stewart_sim stewart_sweep stewart_service
                                          CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(stewart-sim PRIVATE STEWART_VERSION="${PROJECT_VERSION}")
stewart_set_warnings(stewart-sim)
