add_executable(stewart-sim main.cc)
target_link_libraries(stewart-sim PRIVATE stewart_config stewart_sim CLI11::CLI11 spdlog::spdlog)
target_compile_definitions(stewart-sim PRIVATE STEWART_VERSION="${PROJECT_VERSION}")
stewart_set_warnings(stewart-sim)
