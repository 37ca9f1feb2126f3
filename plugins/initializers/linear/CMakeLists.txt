trajbench_add_plugin(trajbench_linear
  SOURCES linear.cpp
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
