# MCAP container (https://mcap.dev/spec): a writer and a reader, no other dependency.
add_library(stewart_mcap mcap_writer.cc mcap_reader.cc crc32.cc file_set.cc rotating_writer.cc)
target_include_directories(stewart_mcap PUBLIC ${PROJECT_SOURCE_DIR})
stewart_set_warnings(stewart_mcap)
