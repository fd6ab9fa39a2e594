# Process-level tests of the command-line tools.
add_test(NAME stewart_sim_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/stewart_sim_cli_test.sh $<TARGET_FILE:stewart-sim>
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(stewart_sim_cli PROPERTIES TIMEOUT 120)
add_test(NAME services_cli
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/services_cli_test.sh ${PROJECT_BINARY_DIR}/services)
set_tests_properties(services_cli PROPERTIES TIMEOUT 120)
# The README's run commands as written (real deployments on loopback DDS: run alone).
add_test(NAME readme_commands
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/readme_commands_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(readme_commands PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
