# The augmented Lagrangian machinery of gradient-descent, newton and fddp.
trajbench_add_plugin_library(trajbench_al SOURCES augmented_lagrangian.cpp)

# The KKT system factorized through the stage view (block_kkt.h), for the
# structure-exploiting solvers.
trajbench_add_plugin_library(trajbench_block_kkt SOURCES block_kkt.cpp)
