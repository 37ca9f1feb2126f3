trajbench_add_plugin(trajbench_default_init
  SOURCES default.cpp
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
