trajbench_add_plugin(trajbench_gradient_descent
  SOURCES gradient_descent.cpp
  LIBRARIES trajbench_warnings trajbench_al
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
