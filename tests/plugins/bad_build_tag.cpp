// A plugin of the right ABI version built with another toolchain.
#include "trajbench/plugin.h"

extern "C" __attribute__((visibility("default")))
const TrajbenchLibraryDescriptor*
trajbench_plugin_descriptor(void) {
  static const TrajbenchLibraryDescriptor d = {
      TRAJBENCH_ABI_VERSION, "clang-99;libc++-1;eigen-9.9.9;debug;cxx202302",
      nullptr, 0, nullptr};
  return &d;
}
