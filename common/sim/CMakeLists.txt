add_library(stewart_sim closed_loop.cc tracking_metrics.cc summary_json.cc)
target_link_libraries(stewart_sim PUBLIC stewart_control stewart_plant stewart_trajectory
                                  stewart_util)
stewart_set_warnings(stewart_sim)

# The robustness sweep: cases of the shared config, run on worker threads.
add_library(stewart_sweep sweep.cc)
target_link_libraries(stewart_sweep PUBLIC stewart_config stewart_sim PRIVATE stewart_util
                                    Threads::Threads)
stewart_set_warnings(stewart_sweep)
