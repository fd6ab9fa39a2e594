# MCAP container (https://mcap.dev/spec): a writer and a reader (zlib for the CRC-32); a
# recording as a set of files, what a set holds already and the recorder's channels per writer.
add_library(stewart_mcap mcap_writer.cc mcap_reader.cc crc32.cc file_set.cc rotating_writer.cc
                         recorded_set.cc writer_channels.cc)
target_include_directories(stewart_mcap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stewart_mcap PRIVATE ZLIB::ZLIB)
stewart_set_warnings(stewart_mcap)
