trajbench_add_plugin(trajbench_orthogonal_collocation
  SOURCES orthogonal_collocation.cpp
  LIBRARIES trajbench_warnings trajbench_collocation
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
