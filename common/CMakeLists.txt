# One library target per component. Everything here except config/ is pure:
# no I/O, no clocks, no DDS.
add_subdirectory(math)
add_subdirectory(geometry)
add_subdirectory(kinematics)
add_subdirectory(dynamics)
add_subdirectory(control)
add_subdirectory(plant)
add_subdirectory(trajectory)
add_subdirectory(sim)
add_subdirectory(config)
add_subdirectory(util)
