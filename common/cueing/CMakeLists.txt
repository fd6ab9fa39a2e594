add_library(stewart_cueing cueing.cc washout.cc fidelity.cc manoeuvres.cc cue_generator.cc)
target_link_libraries(stewart_cueing PUBLIC stewart_trajectory stewart_geometry stewart_plant)
stewart_set_warnings(stewart_cueing)
