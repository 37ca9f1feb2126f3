trajbench_add_plugin(trajbench_direct_transcription
  SOURCES direct_transcription.cpp
  LIBRARIES trajbench_warnings trajbench_collocation
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
