add_library(stewart_control sliding_mode_controller.cc control_laws.cc)
    target_link_libraries(stewart_control PUBLIC stewart_dynamics stewart_kinematics)
        stewart_set_warnings(stewart_control)
