# What the OMPL initializers share (ompl_common.h).
trajbench_add_plugin_library(trajbench_ompl_common
  SOURCES ompl_common.cpp
  LIBRARIES ${OMPL_LIBRARIES} Eigen3::Eigen)
target_include_directories(trajbench_ompl_common SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
