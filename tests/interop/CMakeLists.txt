# Our MCAP files read by an independent implementation (@mcap/core from npm).
add_test(NAME mcap_core_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mcap_core_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 106)
set_tests_properties(mcap_core_interop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# Flight-sim hosts of other DDS vendors drive the real-time loopback deployment: engage, a
# heave sine, park (foreign_host_test.sh). RTI Connext through npm's rticonnextdds-connector
# (rti_host.js, rti_host.xml); Fast DDS 2.9 (fastdds_host.cc, its types from fastddsgen).
# Each is skipped (exit 77) with the reason when its vendor cannot be had.
add_test(NAME rti_connext_host_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_host_test.sh rti ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 143)
set_tests_properties(rti_connext_host_interop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                     SKIP_RETURN_CODE 77)

find_package(fastrtps 2.9 QUIET)
find_program(STEWART_FASTDDSGEN fastddsgen)
if(fastrtps_FOUND AND STEWART_FASTDDSGEN)
  set(gen ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
  set(gen_sources ${gen}/stewart.cxx ${gen}/stewartPubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${gen_sources} ${gen}/stewart.h ${gen}/stewartPubSubTypes.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}
    COMMAND ${STEWART_FASTDDSGEN} -replace -d ${gen} ${PROJECT_SOURCE_DIR}/idl/stewart.idl
    DEPENDS ${PROJECT_SOURCE_DIR}/idl/stewart.idl
    COMMENT "fastddsgen idl/stewart.idl (the Fast DDS host's types)")
  add_executable(fastdds_host fastdds_host.cc ${gen_sources})
  target_include_directories(fastdds_host SYSTEM PRIVATE ${gen})
  target_link_libraries(fastdds_host PRIVATE fastrtps fastcdr)
  stewart_set_warnings(fastdds_host)
  # The generated code is fastddsgen's, not held to the project's warnings.
  set_source_files_properties(${gen_sources} PROPERTIES COMPILE_OPTIONS "-w")
endif()  # else the test skips, saying what is missing
add_test(NAME fastdds_host_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/foreign_host_test.sh fastdds
                 ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR} 144)
set_tests_properties(fastdds_host_interop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                     SKIP_RETURN_CODE 77)
