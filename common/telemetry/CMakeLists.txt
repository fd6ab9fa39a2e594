# Reading and analysing recordings (stewart-telemetry and the tests).
add_library(stewart_telemetry recording.cc analysis.cc cue_fidelity.cc)
target_link_libraries(stewart_telemetry PUBLIC stewart_mcap stewart_proto stewart_sim stewart_cueing)
stewart_set_warnings(stewart_telemetry)
