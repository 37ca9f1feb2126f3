trajbench_add_plugin(trajbench_single_shooting
  SOURCES single_shooting.cpp
  LIBRARIES trajbench_warnings trajbench_shooting
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
