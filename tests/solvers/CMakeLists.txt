# The solver conformance test: every solver plugin of the build over the
# same small NLPs (its own target, so that other test files do not clash).
add_executable(trajbench_solver_tests solver_conformance_test.cpp)
target_include_directories(trajbench_solver_tests PRIVATE
  ${PROJECT_SOURCE_DIR} ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(trajbench_solver_tests PRIVATE trajbench_host
  trajbench_warnings GTest::gtest_main)
target_compile_definitions(trajbench_solver_tests PRIVATE
  TRAJBENCH_PLUGIN_DIR="${TRAJBENCH_PLUGIN_OUTPUT_DIR}"
  TRAJBENCH_TEST_PLUGIN_DIR="${TRAJBENCH_TEST_PLUGIN_DIR}")
add_dependencies(trajbench_solver_tests test_problems trajbench_problems
  trajbench_hermite_simpson trajbench_linear trajbench_ipopt trajbench_nlopt
  trajbench_gradient_descent trajbench_newton)
gtest_discover_tests(trajbench_solver_tests DISCOVERY_TIMEOUT 60)
