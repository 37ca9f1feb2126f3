# The SDK: headers plus a small static, position-independent library linked
# into the host and into every plugin. Installed with CMake config files so
# that find_package(trajbench) works for plugins built out of tree.
add_library(trajbench_sdk STATIC
  src/sdk/derivative_check.cpp
  src/sdk/kkt.cpp
  src/sdk/lagrange.cpp
  src/sdk/numbers.cpp
  src/sdk/options.cpp
  src/sdk/problem.cpp
  src/sdk/stage_view.cpp
  src/sdk/status.cpp
  src/sdk/trajectory.cpp)
add_library(trajbench::sdk ALIAS trajbench_sdk)
set_target_properties(trajbench_sdk PROPERTIES
  POSITION_INDEPENDENT_CODE ON
  EXPORT_NAME sdk)
target_include_directories(trajbench_sdk PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_compile_features(trajbench_sdk PUBLIC cxx_std_20)
target_link_libraries(trajbench_sdk PUBLIC Eigen3::Eigen
                      PRIVATE $<BUILD_INTERFACE:trajbench_warnings>)
install(TARGETS trajbench_sdk EXPORT trajbenchTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/trajbench DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# The HTML report's script and style sheet, compiled into the host so that
# a report is one self-contained file.
set(TRAJBENCH_REPORT_ASSETS
    ${CMAKE_CURRENT_SOURCE_DIR}/src/host/report_html/report.js
    ${CMAKE_CURRENT_SOURCE_DIR}/src/host/report_html/report.css)
set(TRAJBENCH_REPORT_ASSETS_CPP ${PROJECT_BINARY_DIR}/generated/report_assets.cpp)
add_custom_command(
  OUTPUT ${TRAJBENCH_REPORT_ASSETS_CPP}
  COMMAND ${CMAKE_COMMAND} -DOUT=${TRAJBENCH_REPORT_ASSETS_CPP}
          -DNAMESPACE=trajbench::host
          "-DINPUTS=kReportScript=${CMAKE_CURRENT_SOURCE_DIR}/src/host/report_html/report.js$<SEMICOLON>kReportStyle=${CMAKE_CURRENT_SOURCE_DIR}/src/host/report_html/report.css"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedText.cmake
  DEPENDS ${TRAJBENCH_REPORT_ASSETS} ${CMAKE_CURRENT_SOURCE_DIR}/cmake/EmbedText.cmake
  COMMENT "Embedding the HTML report's assets"
  VERBATIM)

# The host: plugin loader and registry, metrics, one run, JSON output.
add_library(trajbench_host STATIC
  ${TRAJBENCH_REPORT_ASSETS_CPP}
  src/host/cell.cpp
  src/host/compare.cpp
  src/host/conformance.cpp
  src/host/convergence.cpp
  src/host/isolate.cpp
  src/host/loader.cpp
  src/host/metrics.cpp
  src/host/provenance.cpp
  src/host/record.cpp
  src/host/refine.cpp
  src/host/report.cpp
  src/host/report_html.cpp
  src/host/report_table.cpp
  src/host/run.cpp
  src/host/runner.cpp
  src/host/stats.cpp
  src/host/store.cpp
  src/host/suite.cpp
  src/host/suite_reader.cpp
  src/host/verdict.cpp
  src/host/worker.cpp)
target_include_directories(trajbench_host PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
# HostBuildId reads the executable's GNU build id (provenance.cpp).
target_link_options(trajbench_host INTERFACE -Wl,--build-id=sha1)
target_link_libraries(trajbench_host
  PUBLIC trajbench_sdk nlohmann_json::nlohmann_json
  PRIVATE trajbench_warnings fmt::fmt Boost::headers yaml-cpp SQLite::SQLite3
          ${CMAKE_DL_LIBS})
target_compile_definitions(trajbench_host PRIVATE
  TRAJBENCH_VERSION="${PROJECT_VERSION}")
# The git revision of the sources, fixed when they are built.
set(TRAJBENCH_GIT_REVISION_HEADER
    ${PROJECT_BINARY_DIR}/generated/trajbench_git_revision.h)
add_custom_target(trajbench_git_revision
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -DOUT=${TRAJBENCH_GIT_REVISION_HEADER}
          -P ${PROJECT_SOURCE_DIR}/core/cmake/GitRevision.cmake
  BYPRODUCTS ${TRAJBENCH_GIT_REVISION_HEADER}
  COMMENT "Recording the git revision")
add_dependencies(trajbench_host trajbench_git_revision)
target_include_directories(trajbench_host PRIVATE
  ${PROJECT_BINARY_DIR}/generated)

add_executable(trajbench cli/main.cpp cli/harness_cli.cpp)
target_link_libraries(trajbench PRIVATE trajbench_host trajbench_warnings
                      fmt::fmt CLI11::CLI11)
# Every symbol bound when the executable starts, not on first call: a
# suite's workers are forked from the runner (host/worker.h) and would each
# bind again what they call, at the cost of a symbol lookup apiece.
target_link_options(trajbench PRIVATE "LINKER:-z,now")
install(TARGETS trajbench RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
