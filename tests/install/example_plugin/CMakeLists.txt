# Plugins built out of tree against the installed trajbench SDK: an
# initializer, and a problem with derivative code generated at build time.
cmake_minimum_required(VERSION 3.22)
project(trajbench_example_plugin LANGUAGES CXX)
find_package(trajbench REQUIRED)
trajbench_add_plugin(example_hold
  SOURCES example_hold.cpp
  OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)

set(generated ${PROJECT_BINARY_DIR}/generated)
trajbench_generate_derivatives(generate_example_derivatives
  SOURCES generate_example_derivatives.cpp
  DIRECTORY ${generated}
  HEADER example_generated_derivatives.h)
trajbench_add_plugin(example_pendulum
  SOURCES example_pendulum.cpp ${generated}/example_generated_derivatives.h
  OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/plugins)
target_include_directories(example_pendulum PRIVATE ${generated})
add_executable(check_generated
  check_generated.cpp ${generated}/example_generated_derivatives.h)
target_link_libraries(check_generated PRIVATE trajbench::sdk)
target_include_directories(check_generated PRIVATE ${generated})
