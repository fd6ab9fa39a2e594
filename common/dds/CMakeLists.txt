# The only place that includes dds/dds.h directly: RAII wrappers over Cyclone's C API, the
# topic table with each topic's QoS, and IDL <-> Eigen translation.
add_library(stewart_dds dds.cc telemetry.cc topics.cc)
target_link_libraries(stewart_dds PUBLIC stewart_idl stewart_math stewart_util)
stewart_set_warnings(stewart_dds)
# IDL samples <-> their protobuf mirrors, from the topic descriptors' ops and protobuf
# reflection (the recorder, replay). A library of its own: the control services need no
# protobuf.
add_library(stewart_dds_proto proto_convert.cc)
target_include_directories(stewart_dds_proto PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(stewart_dds_proto PUBLIC stewart_idl stewart_proto)
stewart_set_warnings(stewart_dds_proto)
# Cyclone's DDS Security plugins (Debian installs them beside libddsc, in libddsc0debian/).
find_file(STEWART_DDS_SECURITY_AUTH libdds_security_auth.so
  PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE} /usr/lib
  PATH_SUFFIXES libddsc0debian NO_DEFAULT_PATH)
if(NOT STEWART_DDS_SECURITY_AUTH)
  message(FATAL_ERROR "libdds_security_auth.so not found (package libddsc0debian)")
endif()
get_filename_component(stewart_dds_security_dir "${STEWART_DDS_SECURITY_AUTH}" DIRECTORY)
target_compile_definitions(stewart_dds PRIVATE
  STEWART_DDS_SECURITY_PLUGIN_DIR="${stewart_dds_security_dir}")
