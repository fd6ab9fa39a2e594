# Our MCAP files read by an independent implementation (@mcap/core from npm).
add_test(NAME mcap_core_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/mcap_core_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 106)
set_tests_properties(mcap_core_interop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE)

# A flight-sim host of another DDS vendor (RTI Connext through npm's rticonnextdds-connector,
# tests/interop/rti_host.xml) drives the real-time loopback deployment: engage, a heave sine,
# park. Skipped (exit 77) when the Connector cannot be installed or loaded.
add_test(NAME rti_connext_host_interop
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/rti_host_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 143)
set_tests_properties(rti_connext_host_interop PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE
                     SKIP_RETURN_CODE 77)
