trajbench_add_plugin(trajbench_ompl_geometric
  SOURCES ompl_geometric.cpp
  LIBRARIES trajbench_ompl_common fmt::fmt trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
