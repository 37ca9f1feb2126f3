// A plugin built for another ABI version: the loader must reject it before
// reading anything but the version.
#include "trajbench/plugin.h"

extern "C" __attribute__((visibility("default")))
const TrajbenchLibraryDescriptor*
trajbench_plugin_descriptor(void) {
  static const TrajbenchLibraryDescriptor d = {999u, "from-the-future", nullptr,
                                               0, nullptr};
  return &d;
}
