# swingspin_bench: Google Benchmark programs timing the core next to the
# obvious Eigen code for the same result, and the shoulder model (IK, the
# control tick, plans, the simulated rig) against the issue's goals
# (docs/PERFORMANCE.md). Built into build/bin with the rest; deliberately
# not a CTest test (timings are not pass/fail). Run it through tools/bench.
find_package(benchmark REQUIRED)

add_executable(swingspin_bench
  ahrs_bench.cpp
  core_bench.cpp
  frame_solve_bench.cpp
  mirror_bench.cpp
  rig_bench.cpp)
target_link_libraries(swingspin_bench PRIVATE
  swingspin::core swingspin::sim swingspin::rig swingspin::rigfile swingspin::sequence
  benchmark::benchmark_main)
# rig_bench.cpp reads rigs/*.toml and sequences/codman.seq from the source tree.
target_compile_definitions(swingspin_bench PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
swingspin_target_defaults(swingspin_bench)

# swingspin_wire_bench: the drivers' round trips over a pty beside the bare
# pty round trip of the same bytes (wire_bench.cpp). Its own binary because
# it links the test-only pty interposer (libserialport on ptys); like
# swingspin_bench, never installed and not a CTest test. Run it through
# tools/bench --program swingspin_wire_bench.
add_executable(swingspin_wire_bench wire_bench.cpp)
target_link_libraries(swingspin_wire_bench PRIVATE
  swingspin::drivers swingspin::sim swingspin::rigfile swingspin_pty_interposer
  benchmark::benchmark_main)
target_include_directories(swingspin_wire_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests)
target_compile_definitions(swingspin_wire_bench PRIVATE SWINGSPIN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
swingspin_target_defaults(swingspin_wire_bench)

# swingspin_loop_latency: drivers::RtLoop at a fixed rate with an empty tick,
# printing the wake-up latency it records (loop_latency.cpp), for the
# comparison with cyclictest that tools/latency runs. Never installed; not a
# CTest test.
add_executable(swingspin_loop_latency loop_latency.cpp)
target_link_libraries(swingspin_loop_latency PRIVATE swingspin::drivers)
swingspin_target_defaults(swingspin_loop_latency)

# swingspin_mqtt_scale: many stations (swingspin::mqtt::Station) publishing
# into one broker, for tools/mqtt-scale (30 stations at 100 Hz, a view and a
# recorder subscribed: latency, CPU, losses; docs/PERFORMANCE.md). Never
# installed; not a CTest test.
add_executable(swingspin_mqtt_scale mqtt_scale.cpp)
target_link_libraries(swingspin_mqtt_scale PRIVATE swingspin::mqtt nlohmann_json::nlohmann_json)
swingspin_target_defaults(swingspin_mqtt_scale)
