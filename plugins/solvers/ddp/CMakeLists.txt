# The DDP model and backward pass (ddp_model.h), a static library of its own
# so that the tests check it against the block KKT solve.
trajbench_add_plugin_library(trajbench_ddp_model SOURCES ddp_model.cpp)

trajbench_add_plugin(trajbench_fddp
  SOURCES fddp.cpp
  LIBRARIES trajbench_warnings trajbench_al trajbench_ddp_model
  OUTPUT_DIRECTORY ${TRAJBENCH_PLUGIN_OUTPUT_DIR}
  INSTALL)
