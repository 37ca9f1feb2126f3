trajbench_add_plugin(trajbench_newton
  SOURCES newton.cpp
  LIBRARIES trajbench_warnings trajbench_al
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
