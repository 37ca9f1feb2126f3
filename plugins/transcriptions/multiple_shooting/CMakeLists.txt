trajbench_add_plugin(trajbench_multiple_shooting
  SOURCES multiple_shooting.cpp
  LIBRARIES trajbench_warnings trajbench_shooting
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
