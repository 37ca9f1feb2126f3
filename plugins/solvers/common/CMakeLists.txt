# The augmented Lagrangian machinery of gradient-descent and newton: one
# static library linked into both plugins (position-independent, since the
# plugins are shared modules; hidden visibility, so nothing of it is
# exported from them).
add_library(trajbench_al STATIC augmented_lagrangian.cpp)
target_include_directories(trajbench_al PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajbench_al PUBLIC trajbench_sdk PRIVATE trajbench_warnings)
set_target_properties(trajbench_al PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)

# The KKT system factorized through the stage view (block_kkt.h), for the
# structure-exploiting solvers.
add_library(trajbench_block_kkt STATIC block_kkt.cpp)
target_include_directories(trajbench_block_kkt PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajbench_block_kkt PUBLIC trajbench_sdk PRIVATE trajbench_warnings)
set_target_properties(trajbench_block_kkt PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
