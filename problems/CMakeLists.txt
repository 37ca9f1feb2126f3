trajbench_add_plugin(trajbench_problems
  SOURCES problems.cpp
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
