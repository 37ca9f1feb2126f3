trajbench_add_plugin(trajbench_hermite_simpson
  SOURCES hermite_simpson.cpp compressed_nlp.cpp
  LIBRARIES trajbench_warnings trajbench_collocation
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
