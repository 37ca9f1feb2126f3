cmake_minimum_required(VERSION 3.22)
project(trajbench VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TRAJBENCH_WERROR "Treat compiler warnings as errors (the CI build)" OFF)
option(TRAJBENCH_BUILD_TESTS "Build the test suite" ON)
option(TRAJBENCH_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
# Plugins go where the installed layout puts them, relative to bin/, so that
# build/bin/trajbench finds build/lib/trajbench/plugins without any path.
set(TRAJBENCH_PLUGIN_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/trajbench/plugins)
set(TRAJBENCH_PLUGIN_OUTPUT_DIR ${PROJECT_BINARY_DIR}/lib/trajbench/plugins)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
find_package(fmt REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Boost.Odeint is header-only.
find_package(yaml-cpp REQUIRED)    # Suite files.
find_package(SQLite3 REQUIRED)     # The results store.
find_package(ompl REQUIRED)        # The OMPL initializers.

# Project warnings; applied to every target of this tree, never exported.
add_library(trajbench_warnings INTERFACE)
target_compile_options(trajbench_warnings INTERFACE -Wall -Wextra -Wpedantic
                       $<$<BOOL:${TRAJBENCH_WERROR}>:-Werror>)

include(core/cmake/TrajbenchPlugin.cmake)

add_subdirectory(core)
add_subdirectory(problems)
add_subdirectory(plugins)

if(TRAJBENCH_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TRAJBENCH_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()

# share/trajbench: the problem sets, the suites and the scripts that work on
# a results database, in the build tree (links into the sources, so edits
# count at once) and in the install. The binary finds the sets at
# <exe>/../share/trajbench/sets in both, never through the source path.
set(TRAJBENCH_DATA_DIR ${CMAKE_INSTALL_DATADIR}/trajbench)
file(MAKE_DIRECTORY ${PROJECT_BINARY_DIR}/share/trajbench)
foreach(pair "sets;problems/sets" "suites;benchmarks/suites")
  list(GET pair 0 name)
  list(GET pair 1 from)
  file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${from}
       ${PROJECT_BINARY_DIR}/share/trajbench/${name} SYMBOLIC)
  install(DIRECTORY ${from}/ DESTINATION ${TRAJBENCH_DATA_DIR}/${name})
endforeach()
install(PROGRAMS scripts/plot DESTINATION ${TRAJBENCH_DATA_DIR}/scripts)
# The plot script reads the database through the results module beside it.
install(FILES scripts/trajbench_results.py
        DESTINATION ${TRAJBENCH_DATA_DIR}/scripts)
install(PROGRAMS scripts/cluster/slurm-array.sh
        DESTINATION ${TRAJBENCH_DATA_DIR}/scripts/cluster)

include(CMakePackageConfigHelpers)
configure_package_config_file(core/cmake/trajbenchConfig.cmake.in
  ${PROJECT_BINARY_DIR}/trajbenchConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajbench)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/trajbenchConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/trajbenchConfig.cmake
              ${PROJECT_BINARY_DIR}/trajbenchConfigVersion.cmake
              core/cmake/TrajbenchPlugin.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajbench)
install(EXPORT trajbenchTargets NAMESPACE trajbench::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/trajbench)
