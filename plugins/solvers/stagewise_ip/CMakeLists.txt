trajbench_add_plugin(trajbench_stagewise_ip
  SOURCES stagewise_ip.cpp
  LIBRARIES trajbench_warnings trajbench_block_kkt
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
