# trajbench_add_plugin(<target> SOURCES <src>... [LIBRARIES <lib>...]
#                      [OUTPUT_DIRECTORY <dir>] [INSTALL])
#
# Builds one plugin: a MODULE library with hidden visibility that links the
# SDK, so that its only exported symbol is the entry point the registration
# macro defines. Works in this tree and for plugins built out of tree after
# find_package(trajbench).
function(trajbench_add_plugin target)
  cmake_parse_arguments(ARG "INSTALL" "OUTPUT_DIRECTORY" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${target} MODULE ${ARG_SOURCES})
  if(TARGET trajbench::sdk)
    target_link_libraries(${target} PRIVATE trajbench::sdk)
  else()
    target_link_libraries(${target} PRIVATE trajbench_sdk)
  endif()
  target_link_libraries(${target} PRIVATE ${ARG_LIBRARIES})
  set_target_properties(${target} PROPERTIES
    PREFIX ""
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
  # Unresolved symbols are load errors at link time, not at dlopen time.
  target_link_options(${target} PRIVATE -Wl,--no-undefined)
  if(ARG_OUTPUT_DIRECTORY)
    set_target_properties(${target} PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${ARG_OUTPUT_DIRECTORY})
  endif()
  set_property(GLOBAL APPEND PROPERTY TRAJBENCH_PLUGIN_TARGETS ${target})
  if(ARG_INSTALL)
    install(TARGETS ${target} LIBRARY DESTINATION ${TRAJBENCH_PLUGIN_INSTALL_DIR})
  endif()
endfunction()

# Builds the generator program `target` from SOURCES (a main that calls
# trajbench::codegen::WriteGeneratedHeader) and runs it to write
# DIRECTORY/HEADER, the derivative code of its models (trajbench/codegen.h).
# A target that includes the header lists it among its sources (same
# directory) or depends on a target that does.
function(trajbench_generate_derivatives target)
  cmake_parse_arguments(ARG "" "DIRECTORY;HEADER" "SOURCES" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  if(TARGET trajbench::sdk)
    target_link_libraries(${target} PRIVATE trajbench::sdk)
  else()
    target_link_libraries(${target} PRIVATE trajbench_sdk)
  endif()
  add_custom_command(
    OUTPUT ${ARG_DIRECTORY}/${ARG_HEADER}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ARG_DIRECTORY}
    COMMAND ${target} ${ARG_DIRECTORY}/${ARG_HEADER}
    DEPENDS ${target}
    COMMENT "Generating derivative code: ${ARG_HEADER}"
    VERBATIM)
endfunction()
