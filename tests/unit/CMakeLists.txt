include(GoogleTest)

# One test executable per unit, mirroring common/.
function(stewart_unit_test name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
  stewart_set_warnings(${name})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 300)
endfunction()

stewart_unit_test(rotation_test LIBS stewart_kinematics)
stewart_unit_test(kinematics_test LIBS stewart_kinematics)
stewart_unit_test(dynamics_test LIBS stewart_dynamics stewart_plant)
stewart_unit_test(plant_test LIBS stewart_plant)
stewart_unit_test(controller_test LIBS stewart_control stewart_plant)
stewart_unit_test(closed_loop_test LIBS stewart_sim stewart_config)
stewart_unit_test(config_test LIBS stewart_config)
stewart_unit_test(json_writer_test LIBS stewart_util)
