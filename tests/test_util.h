// Shared helpers of the tests: the registry of the build tree's plugins.
#ifndef TRAJBENCH_TESTS_TEST_UTIL_H_
#define TRAJBENCH_TESTS_TEST_UTIL_H_

#include <gtest/gtest.h>

#include "host/loader.h"

namespace trajbench::testing {

// Every plugin of this build (build/lib/trajbench/plugins) and the test
// models (tests/test_models.h), loaded once.
inline const host::Registry& BuildRegistry() {
  static const host::Registry* registry = [] {
    auto* r = new host::Registry;
    r->LoadDirectory(TRAJBENCH_PLUGIN_DIR);
    r->LoadDirectory(TRAJBENCH_TEST_PLUGIN_DIR);
    for (const auto& f : r->failures()) {
      ADD_FAILURE() << f.path << ": " << f.reason;
    }
    return r;
  }();
  return *registry;
}

inline std::vector<std::string> ProblemNames() {
  std::vector<std::string> names;
  for (const auto& p : BuildRegistry().plugins()) {
    if (p.kind == PluginKind::kProblem) names.push_back(p.name);
  }
  return names;
}

}  // namespace trajbench::testing

#endif  // TRAJBENCH_TESTS_TEST_UTIL_H_
