# swingspin_bench: Google Benchmark programs timing the core next to the
# obvious Eigen code for the same result (docs/PERFORMANCE.md). Built into
# build/bin with the rest; deliberately not a CTest test (timings are not
# pass/fail). Run it through tools/bench.
find_package(benchmark REQUIRED)

add_executable(swingspin_bench
  core_bench.cpp
  frame_solve_bench.cpp)
target_link_libraries(swingspin_bench PRIVATE swingspin::core benchmark::benchmark_main)
swingspin_target_defaults(swingspin_bench)
