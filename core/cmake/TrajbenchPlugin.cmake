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

# trajbench_add_plugin_library(<target> SOURCES <src>... [LIBRARIES <lib>...])
#
# A static library that plugins share: position-independent (it is linked
# into shared modules) with hidden visibility (nothing of it is exported
# from them), its folder as its public include directory, the SDK and
# LIBRARIES linked publicly.
function(trajbench_add_plugin_library target)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBRARIES" ${ARGN})
  add_library(${target} STATIC ${ARG_SOURCES})
  target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  if(TARGET trajbench::sdk)
    target_link_libraries(${target} PUBLIC trajbench::sdk)
  else()
    target_link_libraries(${target} PUBLIC trajbench_sdk)
  endif()
  target_link_libraries(${target} PUBLIC ${ARG_LIBRARIES})
  if(TARGET trajbench_warnings)
    target_link_libraries(${target} PRIVATE trajbench_warnings)
  endif()
  set_target_properties(${target} PROPERTIES
    POSITION_INDEPENDENT_CODE ON
    CXX_VISIBILITY_PRESET hidden
    VISIBILITY_INLINES_HIDDEN ON)
endfunction()

# trajbench_generate_derivatives(<target> SOURCES <src>...
#                                DIRECTORY <dir> HEADER <name>)
#
# Builds the generator program <target> from SOURCES (a main that calls
# trajbench::codegen::WriteGeneratedHeader) and defines the target
# <target>_header, which runs it to write DIRECTORY/HEADER, the derivative
# code of its models (trajbench/codegen.h). The generator runs once per
# change of its program (its sources or the SDK), never on a rebuild that
# changes nothing: the command's output is a stamp file, touched after each
# run, while the header is a by-product that the program rewrites only when
# its text changes (so that what includes it recompiles only then). Targets
# that include the header call trajbench_use_generated_derivatives(): one
# target owns the command, so parallel builds never run two copies of it.
function(trajbench_generate_derivatives target)
  cmake_parse_arguments(ARG "" "DIRECTORY;HEADER" "SOURCES" ${ARGN})
  add_executable(${target} ${ARG_SOURCES})
  if(TARGET trajbench::sdk)
    target_link_libraries(${target} PRIVATE trajbench::sdk)
  else()
    target_link_libraries(${target} PRIVATE trajbench_sdk)
  endif()
  set(stamp ${CMAKE_CURRENT_BINARY_DIR}/${target}.stamp)
  add_custom_command(
    OUTPUT ${stamp}
    BYPRODUCTS ${ARG_DIRECTORY}/${ARG_HEADER}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${ARG_DIRECTORY}
    COMMAND ${target} ${ARG_DIRECTORY}/${ARG_HEADER}
    COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
    DEPENDS ${target}
    COMMENT "Generating derivative code: ${ARG_HEADER}"
    VERBATIM)
  add_custom_target(${target}_header DEPENDS ${stamp})
  set_target_properties(${target}_header PROPERTIES
    TRAJBENCH_GENERATED_DIRECTORY ${ARG_DIRECTORY})
endfunction()

# trajbench_use_generated_derivatives(<consumer> <generator>)
#
# <consumer> includes the header that trajbench_generate_derivatives(
# <generator> ...) writes: it is built after the header and finds it on its
# include path.
function(trajbench_use_generated_derivatives consumer generator)
  add_dependencies(${consumer} ${generator}_header)
  get_target_property(dir ${generator}_header TRAJBENCH_GENERATED_DIRECTORY)
  target_include_directories(${consumer} PRIVATE ${dir})
endfunction()
