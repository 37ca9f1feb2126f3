trajbench_add_plugin(trajbench_ipopt
  SOURCES ipopt_solver.cpp
  LIBRARIES trajbench_warnings PkgConfig::IPOPT
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
