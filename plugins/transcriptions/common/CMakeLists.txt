# The engine shared by the collocation-type transcriptions.
trajbench_add_plugin_library(trajbench_collocation
  SOURCES collocation_nlp.cpp orthogonal_points.cpp)
# The integrators of the shooting transcriptions.
trajbench_add_plugin_library(trajbench_shooting SOURCES integrator.cpp)
