# What every service main shares: CLI conventions, config loading, logging, clean shutdown, and
# ChildProcess, the one way the project starts another program (launcher, tests, gnuplot).
add_library(stewart_service service.cc child_process.cc udp_socket.cc)
target_link_libraries(stewart_service PUBLIC stewart_config CLI11::CLI11 spdlog::spdlog Threads::Threads)
target_compile_definitions(stewart_service PUBLIC STEWART_VERSION="${PROJECT_VERSION}")
stewart_set_warnings(stewart_service)
