# The engine shared by the collocation-type transcriptions.
add_library(trajbench_collocation STATIC collocation_nlp.cpp orthogonal_points.cpp)
# The integrators of the shooting transcriptions.
add_library(trajbench_shooting STATIC integrator.cpp)
set_target_properties(trajbench_shooting PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(trajbench_shooting PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajbench_shooting PUBLIC trajbench_sdk PRIVATE trajbench_warnings)
set_target_properties(trajbench_collocation PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  CXX_VISIBILITY_PRESET hidden
  VISIBILITY_INLINES_HIDDEN ON)
target_include_directories(trajbench_collocation PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(trajbench_collocation PUBLIC trajbench_sdk PRIVATE trajbench_warnings)
