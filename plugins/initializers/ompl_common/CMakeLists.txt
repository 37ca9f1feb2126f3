# What the OMPL initializers share (ompl_common.h).
add_library(trajbench_ompl_common STATIC ompl_common.cpp)
set_target_properties(trajbench_ompl_common PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(trajbench_ompl_common
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
  SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
target_link_libraries(trajbench_ompl_common
  PUBLIC trajbench_sdk ${OMPL_LIBRARIES} Eigen3::Eigen
  PRIVATE trajbench_warnings)
