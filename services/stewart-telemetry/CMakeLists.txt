add_executable(stewart-telemetry main.cc report.cc csv_export.cc compare_report.cc plot.cc replay.cc
                                 fidelity_report.cc compare.cc)
target_link_libraries(stewart-telemetry PRIVATE stewart_telemetry stewart_config stewart_util
                                                stewart_service stewart_dds stewart_dds_proto stewart_security stewart_cueing CLI11::CLI11
                                                spdlog::spdlog)
target_compile_definitions(stewart-telemetry PRIVATE STEWART_VERSION="${PROJECT_VERSION}")
stewart_set_warnings(stewart-telemetry)
