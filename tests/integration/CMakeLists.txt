# Integration tests: real service processes over DDS on loopback, each on its own domain id.
# stewart_integration_test(NAME LIBS ... SERVICES ... TIMEOUT S [LOCK]): a gtest executable
# that starts the SERVICES' executables (built first), with the loopback Cyclone config.
# Every one links stewart_service for ChildProcess, which process.h wraps.
# LOCK: the test runs alone (RUN_SERIAL): no other test shares the two cores with it.
function(stewart_integration_test name)
  cmake_parse_arguments(ARG "LOCK" "TIMEOUT" "LIBS;SERVICES" ${ARGN})
  add_executable(${name} ${name}.cc)
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} stewart_service GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR})
  target_compile_definitions(${name} PRIVATE
    STEWART_SERVICES_DIR="${PROJECT_BINARY_DIR}/services"
    STEWART_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    STEWART_TEST_WORK_DIR="${CMAKE_CURRENT_BINARY_DIR}")
  stewart_set_warnings(${name})
  add_dependencies(${name} ${ARG_SERVICES})
  set(lock)
  if(ARG_LOCK)
    set(lock RUN_SERIAL TRUE)
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 30
    PROPERTIES TIMEOUT ${ARG_TIMEOUT} ${lock}
               ENVIRONMENT "CYCLONEDDS_URI=file://${PROJECT_SOURCE_DIR}/deploy/cyclonedds-loopback.xml")
endfunction()

set(deployment_services stewart-sim stewart-launch stewart-plant stewart-controller
    stewart-cueing stewart-recorder stewart-host-demo stewart-telemetry)

# The deployments run alone (LOCK): each is four or more busy processes on two cores, and the
# tests check timings of the platform (fault detection within the command deadline plus a
# period, ride-through of a 50 ms stall) and require a recorder that lost nothing. What they
# count is the run's own (recording_helpers.h: what the services published is what the
# recording holds; the modes of the recorded states are the plant's log), never a number of
# periods a real-time run was expected to reach. (Before the telemetry batches a lockstep
# run beside a unit test once starved its recorder past the writers' history; the batch
# queues now absorb ~2 s of a lockstep run.) The domain ids still differ, so the tests are also
# safe when run in parallel by hand.
stewart_integration_test(deployment_test LOCK TIMEOUT 300
  LIBS stewart_mcap stewart_proto stewart_util SERVICES ${deployment_services})

# stewart-telemetry on real recordings.
stewart_integration_test(telemetry_test LOCK TIMEOUT 300
  LIBS stewart_mcap stewart_util SERVICES ${deployment_services})

# Telemetry batches in one process (domains 110, 112, 113) and a service's --ready-fd (domain 111).
stewart_integration_test(telemetry_batch_test TIMEOUT 120
  LIBS stewart_dds SERVICES stewart-controller)

# The X-Plane UDP bridge as a process (loopback UDP port 49517, DDS domain 108).
stewart_integration_test(xplane_bridge_test TIMEOUT 120
  LIBS stewart_dds stewart_security stewart_xplane stewart_util SERVICES stewart-xplane-bridge)

# The plant's safety supervisor through real processes (domains 120-124): a rogue participant,
# a killed controller, a stopped plant, two platforms on one domain.
stewart_integration_test(safety_test LOCK TIMEOUT 300
  LIBS stewart_dds stewart_security stewart_mcap stewart_proto stewart_util SERVICES ${deployment_services})

# The real-time loop under stalls (SIGSTOP) and kills of each process, and the whole deployment
# paused (domains 125-133, 153-154).
stewart_integration_test(availability_test LOCK TIMEOUT 300
  LIBS stewart_mcap stewart_proto stewart_util SERVICES ${deployment_services})

# The plant's controller ids with controllers coming and going (domain 114).
stewart_integration_test(controller_ids_test TIMEOUT 120 LIBS stewart_dds SERVICES stewart-plant)

# DDS Security (domains 134-139): the site PKI of deploy/security/make-pki.sh, the secured
# lockstep and real-time deployments, refused rogues, hosts, files and forgeries.
stewart_integration_test(security_test LOCK TIMEOUT 400
  LIBS stewart_dds stewart_security stewart_mcap stewart_proto stewart_util
  SERVICES ${deployment_services} stewart-security)

# Several hosts on one machine: network namespaces joined by veth links on a bridge (root;
# skipped otherwise). Domains 140-142.
add_test(NAME netns_deployment
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/netns_test.sh ${PROJECT_BINARY_DIR}
                 ${PROJECT_SOURCE_DIR} 140)
set_tests_properties(netns_deployment PROPERTIES TIMEOUT 420 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# The actuator bridge over the UDP drive protocol with stewart-drive-sim as the hardware
# (domains 145-147, UDP 127.0.0.1:47145-47147): lockstep == stewart-sim under hostile
# datagrams, a killed plant -> STO and brakes -> restart, RESET, ENGAGE; a stalled drive sim.
stewart_integration_test(drives_test LOCK TIMEOUT 300
  LIBS stewart_dds stewart_security stewart_drive stewart_mcap stewart_proto stewart_util
  SERVICES ${deployment_services} stewart-drive-sim)

# Issue 17, a recording survives its recorder (domains 148-152): a killed recorder restarted
# within the catch-up window loses nothing; after it the gap is counted; rotation; a full disk.
stewart_integration_test(recording_test LOCK TIMEOUT 240
  LIBS stewart_mcap stewart_proto stewart_util SERVICES ${deployment_services})
