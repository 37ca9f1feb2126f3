trajbench_add_plugin(trajbench_ompl_control
  SOURCES ompl_control.cpp
  LIBRARIES trajbench_ompl_common fmt::fmt trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
