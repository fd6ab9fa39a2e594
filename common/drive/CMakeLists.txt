# The cyclic drive protocol (codec, sequence filter) and the drive simulator's model. Pure.
add_library(stewart_drive drive_protocol.cc drive_simulator.cc)
target_link_libraries(stewart_drive PUBLIC stewart_plant stewart_mcap)
stewart_set_warnings(stewart_drive)
