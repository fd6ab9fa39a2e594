# One library target per component. The math, the models and every decision (math, geometry,
# kinematics, dynamics, control, plant, trajectory, sim, cueing, drive's protocol and simulator,
# xplane's decoding, telemetry's analyses, util) are pure: no I/O, no clocks, no DDS. The rest
# is the services' edges, each in one place: config/ reads TOML files, dds/ is the only user of
# Cyclone DDS, service/ the only reader of clocks (and signals, processes, sockets), mcap/
# reads and writes recordings (telemetry/ finds a recording's files and statistics beside it),
# security/ reads the PKI's files.
add_subdirectory(math)
add_subdirectory(geometry)
add_subdirectory(kinematics)
add_subdirectory(dynamics)
add_subdirectory(control)
add_subdirectory(plant)
add_subdirectory(trajectory)
add_subdirectory(sim)
add_subdirectory(cueing)
add_subdirectory(config)
add_subdirectory(util)
add_subdirectory(dds)
add_subdirectory(service)
add_subdirectory(security)
add_subdirectory(mcap)
add_subdirectory(telemetry)
add_subdirectory(xplane)
add_subdirectory(drive)
