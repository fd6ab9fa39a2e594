add_library(stewart_util json_writer.cc json_reader.cc recorder_stats.cc)
target_include_directories(stewart_util PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stewart_util PRIVATE nlohmann_json::nlohmann_json)
stewart_set_warnings(stewart_util)
