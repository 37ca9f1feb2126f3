# A plugin built out of tree against the installed trajbench SDK.
cmake_minimum_required(VERSION 3.22)
project(trajbench_example_plugin LANGUAGES CXX)
find_package(trajbench REQUIRED)
trajbench_add_plugin(example_hold
  SOURCES example_hold.cpp
  OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
