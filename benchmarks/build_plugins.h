// The benchmark programs' plugins: the build's plugin directory, loaded
// once.
#ifndef TRAJBENCH_BENCHMARKS_BUILD_PLUGINS_H_
#define TRAJBENCH_BENCHMARKS_BUILD_PLUGINS_H_

#include "host/loader.h"

namespace trajbench::benchmarks {

inline const host::Registry& Plugins() {
  static const host::Registry* r = [] {
    auto* reg = new host::Registry;
    reg->LoadDirectory(TRAJBENCH_PLUGIN_DIR);
    return reg;
  }();
  return *r;
}

}  // namespace trajbench::benchmarks

#endif  // TRAJBENCH_BENCHMARKS_BUILD_PLUGINS_H_
