add_library(stewart_sim closed_loop.cc tracking_metrics.cc summary_json.cc)
target_link_libraries(stewart_sim PUBLIC stewart_control stewart_plant stewart_trajectory
                                  PRIVATE stewart_util)
stewart_set_warnings(stewart_sim)
