# Process-level tests of the command-line tools.
add_test(NAME stewart_sim_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stewart_sim_cli_test.sh $<TARGET_FILE:stewart-sim>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(stewart_sim_cli PROPERTIES TIMEOUT 120)
add_test(NAME services_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/services_cli_test.sh ${PROJECT_BINARY_DIR}/services)
set_tests_properties(services_cli PROPERTIES TIMEOUT 120)
