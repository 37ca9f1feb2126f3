# The engine shared by the collocation-type transcriptions.
add_library(trajbench_collocation STATIC collocation_nlp.cpp)
set_target_properties(trajbench_collocation PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(trajbench_collocation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajbench_collocation PUBLIC trajbench_sdk PRIVATE trajbench_warnings)
