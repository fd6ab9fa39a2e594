add_executable(stewart-launch main.cc run_summary.cc)
target_link_libraries(stewart-launch PRIVATE stewart_service stewart_security stewart_util stewart_mcap)
target_compile_definitions(stewart-launch PRIVATE STEWART_SERVICES_DIR="${PROJECT_BINARY_DIR}/services"
                                                  STEWART_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
stewart_set_warnings(stewart-launch)
