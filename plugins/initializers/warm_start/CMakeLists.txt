trajbench_add_plugin(trajbench_warm_start
  SOURCES warm_start.cpp
  LIBRARIES fmt::fmt nlohmann_json::nlohmann_json SQLite::SQLite3
            trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
