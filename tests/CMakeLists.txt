find_package(GTest REQUIRED)
include(GoogleTest)

# Deliberately broken plugins for the loader tests, kept out of the default
# plugin directory.
set(TRAJBENCH_BROKEN_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/broken_plugins)
foreach(broken bad_abi bad_build_tag no_entry throwing_factory)
  trajbench_add_plugin(broken_${broken}
    SOURCES plugins/${broken}.cpp
    OUTPUT_DIRECTORY ${TRAJBENCH_BROKEN_PLUGIN_DIR})
endforeach()
# Libraries that crash, exit or hang at load (Loading::kIsolated).
set(load_faults crash_at_load exit_at_load hang_at_load)
foreach(fault IN LISTS load_faults)
  list(FIND load_faults ${fault} index)
  math(EXPR code "${index} + 1")
  trajbench_add_plugin(broken_${fault}
    SOURCES plugins/load_faults.cpp
    OUTPUT_DIRECTORY ${TRAJBENCH_BROKEN_PLUGIN_DIR})
  target_compile_definitions(broken_${fault} PRIVATE LOAD_FAULT=${code})
endforeach()

# Plugins that crash, hang, exhaust memory and return NaN, for the suite
# runner's isolation tests, and solvers that are none (one claims solved at
# a feasible point, one reports the stage view it is given); kept out of
# the default plugin directory.
set(TRAJBENCH_FAULT_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/fault_plugins)
foreach(fault fault_solvers feasibility_solver nan_problem stage_probe_solver)
  trajbench_add_plugin(test_${fault}
    SOURCES plugins/${fault}.cpp
    LIBRARIES trajbench_warnings
    OUTPUT_DIRECTORY ${TRAJBENCH_FAULT_PLUGIN_DIR})
endforeach()

# One solver in two builds of two versions, each in a directory of its own
# (versioned run keys).
foreach(v 1 2)
  trajbench_add_plugin(test_versioned_v${v}
    SOURCES plugins/versioned_solver.cpp
    LIBRARIES trajbench_warnings
    OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/tests/versioned_v${v})
  target_compile_definitions(test_versioned_v${v} PRIVATE
    TRAJBENCH_TEST_VERSION="${v}.0")
endforeach()

# The same solver built without NDEBUG, as a Debug build is: it loads into
# a Release host, whose build tag differs from its own only there.
set(TRAJBENCH_DEBUG_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/versioned_debug)
trajbench_add_plugin(test_versioned_debug
  SOURCES plugins/versioned_solver.cpp
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_DEBUG_PLUGIN_DIR})
target_compile_definitions(test_versioned_debug PRIVATE
  TRAJBENCH_TEST_VERSION="3.0")
target_compile_options(test_versioned_debug PRIVATE -UNDEBUG)

# Test models as a problem library of their own.
set(TRAJBENCH_TEST_PLUGIN_DIR ${PROJECT_BINARY_DIR}/tests/test_plugins)
trajbench_add_plugin(test_problems
  SOURCES plugins/test_problems.cpp
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_TEST_PLUGIN_DIR})

add_executable(trajbench_tests
  derivative_test.cpp
  second_order_test.cpp
  point_hessian_test.cpp
  problem_model_test.cpp
  hermite_simpson_test.cpp
  orthogonal_points_test.cpp
  loader_test.cpp
  options_test.cpp
  trajectory_test.cpp
  metrics_test.cpp
  kkt_test.cpp
  stats_test.cpp
  verdict_test.cpp
  record_test.cpp
  transcription_conformance_test.cpp
  free_final_time_test.cpp
  convergence_test.cpp
  suite_test.cpp
  initializer_test.cpp
  integrator_test.cpp
  refine_test.cpp
  dual_map_test.cpp
  block_kkt_test.cpp
  stagewise_ip_test.cpp
  fddp_test.cpp)
target_include_directories(trajbench_tests PRIVATE ${PROJECT_SOURCE_DIR})
target_link_libraries(trajbench_tests PRIVATE trajbench_host trajbench_shooting
                      trajbench_collocation trajbench_block_kkt trajbench_ddp_model trajbench_warnings SQLite::SQLite3
                      GTest::gtest_main)
target_compile_definitions(trajbench_tests PRIVATE
  TRAJBENCH_PLUGIN_DIR="${TRAJBENCH_PLUGIN_OUTPUT_DIR}"
  TRAJBENCH_BROKEN_PLUGIN_DIR="${TRAJBENCH_BROKEN_PLUGIN_DIR}"
  TRAJBENCH_DEBUG_PLUGIN_DIR="${TRAJBENCH_DEBUG_PLUGIN_DIR}"
  TRAJBENCH_TEST_PLUGIN_DIR="${TRAJBENCH_TEST_PLUGIN_DIR}"
  TRAJBENCH_FAULT_PLUGIN_DIR="${TRAJBENCH_FAULT_PLUGIN_DIR}")
# Every plugin of the tree is built before the tests run (they enumerate
# them at run time).
get_property(all_plugins GLOBAL PROPERTY TRAJBENCH_PLUGIN_TARGETS)
add_dependencies(trajbench_tests ${all_plugins} test_stage_probe_solver)
gtest_discover_tests(trajbench_tests DISCOVERY_TIMEOUT 60 DISCOVERY_MODE PRE_TEST
                     PROPERTIES LABELS gtest)

add_test(NAME cli_errors
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:trajbench>)
# No tracked file refers outside the repository, and the documents' relative
# links resolve (greps only; needs no build).
add_test(NAME self_contained
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/self_contained_test.sh
          ${PROJECT_SOURCE_DIR})
add_test(NAME install_out_of_tree_plugin
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh
          ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(install_out_of_tree_plugin PROPERTIES RUN_SERIAL TRUE)
add_subdirectory(codegen)
add_subdirectory(problems)
add_subdirectory(solvers)

add_test(NAME harness_suite_runner
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/harness_test.sh
          $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR})
# The runner starts its own workers (up to 2) and measures nothing timed.
set_tests_properties(harness_suite_runner PROPERTIES PROCESSORS 2)
# A private single-node Slurm cluster (munged, slurmctld, slurmd) runs a
# suite as a job array through scripts/cluster/slurm-array.sh.
add_test(NAME slurm_cluster
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_test.sh
          $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_cluster PROPERTIES PROCESSORS 2 TIMEOUT 900)
add_test(NAME measurement_scripts
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripts_test.sh
          $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR})
set_tests_properties(measurement_scripts PROPERTIES TIMEOUT 300)
add_test(NAME harness_plots
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/plot_test.sh
          $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR})
# The publishable outputs on one database of tests/suites/report.yaml: the
# LaTeX report compiled by pdflatex, the HTML report in headless Chromium,
# the pandas module (tests/report_outputs_test.sh).
set(report_outputs_db ${CMAKE_CURRENT_BINARY_DIR}/report_outputs.db)
add_test(NAME report_outputs_fixture
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_outputs_test.sh fixture
          $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR} ${report_outputs_db})
set_tests_properties(report_outputs_fixture PROPERTIES
  FIXTURES_SETUP report_outputs_db PROCESSORS 2)
foreach(output latex html pandas)
  add_test(NAME report_${output}
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/report_outputs_test.sh ${output}
            $<TARGET_FILE:trajbench> ${PROJECT_SOURCE_DIR} ${report_outputs_db})
  set_tests_properties(report_${output} PROPERTIES
    FIXTURES_REQUIRED report_outputs_db)
endforeach()
