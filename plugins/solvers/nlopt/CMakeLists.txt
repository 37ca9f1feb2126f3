# Debian's libnlopt-dev installs NLoptConfig.cmake (target NLopt::nlopt).
find_package(NLopt 2.7 REQUIRED CONFIG)
trajbench_add_plugin(trajbench_nlopt
  SOURCES nlopt_solver.cpp
  LIBRARIES trajbench_warnings NLopt::nlopt
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
