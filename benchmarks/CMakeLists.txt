find_package(benchmark REQUIRED)
add_executable(trajbench_benchmarks transcription_benchmark.cpp)
target_link_libraries(trajbench_benchmarks PRIVATE trajbench_host trajbench_warnings
                      benchmark::benchmark)
target_compile_definitions(trajbench_benchmarks PRIVATE
  TRAJBENCH_PLUGIN_DIR="${TRAJBENCH_PLUGIN_OUTPUT_DIR}")

# The harness's own cost per run: `trajbench solve` processes, timed from
# outside (run_overhead_benchmark.cpp).
add_executable(trajbench_run_overhead_benchmark run_overhead_benchmark.cpp)
target_link_libraries(trajbench_run_overhead_benchmark PRIVATE
  trajbench_warnings benchmark::benchmark nlohmann_json::nlohmann_json)
target_compile_definitions(trajbench_run_overhead_benchmark PRIVATE
  TRAJBENCH_BINARY="$<TARGET_FILE:trajbench>")
add_dependencies(trajbench_run_overhead_benchmark trajbench)

# The interior point's KKT factorization through the stage view, alone
# (kkt_benchmark.cpp).
add_executable(trajbench_kkt_benchmark kkt_benchmark.cpp)
target_link_libraries(trajbench_kkt_benchmark PRIVATE trajbench_host
                      trajbench_block_kkt trajbench_warnings benchmark::benchmark)
target_compile_definitions(trajbench_kkt_benchmark PRIVATE
  TRAJBENCH_PLUGIN_DIR="${TRAJBENCH_PLUGIN_OUTPUT_DIR}")
