add_library(stewart_plant platform_plant.cc platform_effects.cc mode_machine.cc safety_supervisor.cc
                          plant_run_stats.cc)
target_link_libraries(stewart_plant PUBLIC stewart_dynamics stewart_kinematics stewart_trajectory stewart_control
                                            stewart_util)
stewart_set_warnings(stewart_plant)
