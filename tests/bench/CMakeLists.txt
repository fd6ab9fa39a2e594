# Google Benchmark executables; not part of ctest. Run: build/tests/bench/model_bench
add_executable(model_bench model_bench.cc)
target_link_libraries(model_bench PRIVATE stewart_sim stewart_config benchmark::benchmark)
stewart_set_warnings(model_bench)

# Timing figures of a recorded run (deploy/bench-loop.sh).
add_executable(loop_report loop_report.cc)
target_link_libraries(loop_report PRIVATE stewart_mcap stewart_proto stewart_util)
stewart_set_warnings(loop_report)

# The machine's own 1 kHz wake-up jitter floor (deploy/bench-loop.sh).
add_executable(tick_floor tick_floor.cc)
stewart_set_warnings(tick_floor)

# Telemetry kernels: MCAP write, scan, decode.
add_executable(mcap_bench mcap_bench.cc)
target_link_libraries(mcap_bench PRIVATE stewart_telemetry benchmark::benchmark)
stewart_set_warnings(mcap_bench)

# A synthetic 4-platform domain for the recorder benchmark (deploy/bench-recorder.sh).
add_executable(recorder_load recorder_load.cc)
target_link_libraries(recorder_load PRIVATE stewart_dds stewart_security)
stewart_set_warnings(recorder_load)

# The demand follower before and after issue 10 in closed loop (deploy/follower-figure.sh).
add_executable(follower_figure follower_figure.cc)
target_link_libraries(follower_figure PRIVATE stewart_sim stewart_config stewart_cueing CLI11::CLI11)
stewart_set_warnings(follower_figure)

# Per-CPU heartbeats and every stewart-* thread's scheduler accounting during a run
# (deploy/soak.sh --trace).
add_executable(thread_trace thread_trace.cc)
target_link_libraries(thread_trace PRIVATE stewart_util Threads::Threads)
stewart_set_warnings(thread_trace)

# A long recording without flying it, for the bounded-memory summary (deploy/bench-summary.sh).
add_executable(synthetic_recording synthetic_recording.cc)
target_link_libraries(synthetic_recording PRIVATE stewart_mcap stewart_proto)
stewart_set_warnings(synthetic_recording)

# IdlToProto (common/dds/proto_convert.h) against the hand-written translation it replaced.
add_executable(proto_convert_bench proto_convert_bench.cc)
target_link_libraries(proto_convert_bench PRIVATE stewart_dds_proto benchmark::benchmark)
stewart_set_warnings(proto_convert_bench)
