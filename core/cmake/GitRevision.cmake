# Writes OUT, a header defining TRAJBENCH_GIT_REVISION as `git describe` of
# SOURCE_DIR at build time, rewriting it only when the revision changed (so
# that an unchanged tree rebuilds nothing). Run by the trajbench_git_revision
# target on every build: the revision recorded with results is that of the
# sources the binary was built from, not of the checkout at run time.
execute_process(
  COMMAND git -C "${SOURCE_DIR}" describe --always --dirty --abbrev=12
  OUTPUT_VARIABLE revision
  OUTPUT_STRIP_TRAILING_WHITESPACE
  ERROR_QUIET
  RESULT_VARIABLE status)
if(NOT status EQUAL 0 OR revision STREQUAL "")
  set(revision "unknown")
endif()
set(content "#define TRAJBENCH_GIT_REVISION \"${revision}\"\n")
set(old "")
if(EXISTS "${OUT}")
  file(READ "${OUT}" old)
endif()
if(NOT old STREQUAL content)
  file(WRITE "${OUT}" "${content}")
endif()
