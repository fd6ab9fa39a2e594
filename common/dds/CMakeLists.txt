# The only place that includes dds/dds.h directly: RAII wrappers over Cyclone's C API, the
# topic table with each topic's QoS, and IDL <-> Eigen translation.
add_library(stewart_dds dds.cc telemetry.cc topics.cc)
target_link_libraries(stewart_dds PUBLIC stewart_idl stewart_math)
stewart_set_warnings(stewart_dds)
