# The derivative code of the built-in models, generated at build time by
# tracing them (trajbench/codegen.h), then compiled into the plugin.
set(TRAJBENCH_GENERATED_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated)
trajbench_generate_derivatives(trajbench_generate_derivatives
  SOURCES generate_derivatives.cpp
  DIRECTORY ${TRAJBENCH_GENERATED_DIR}
  HEADER trajbench_generated_derivatives.h)
target_link_libraries(trajbench_generate_derivatives PRIVATE trajbench_warnings)

trajbench_add_plugin(trajbench_problems
  SOURCES problems.cpp ${TRAJBENCH_GENERATED_DIR}/trajbench_generated_derivatives.h
  LIBRARIES trajbench_warnings
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
target_include_directories(trajbench_problems PRIVATE ${TRAJBENCH_GENERATED_DIR})
# For tests/codegen, which compares this code with SecondOrder.
set(TRAJBENCH_GENERATED_DIR ${TRAJBENCH_GENERATED_DIR} PARENT_SCOPE)
