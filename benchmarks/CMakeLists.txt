find_package(benchmark REQUIRED)
add_executable(trajbench_benchmarks transcription_benchmark.cpp)
target_link_libraries(trajbench_benchmarks PRIVATE trajbench_host trajbench_warnings
                      benchmark::benchmark)
target_compile_definitions(trajbench_benchmarks PRIVATE
  TRAJBENCH_PLUGIN_DIR="${TRAJBENCH_PLUGIN_OUTPUT_DIR}")
