// One solver built twice with two versions (tests/CMakeLists.txt builds it
// into versioned_v1/ and versioned_v2/), for the versioned run keys: a
// database must tell the two builds apart and --resume must rerun exactly
// the cells of the rebuilt plugin. It returns the initial point.
#include "trajbench/plugin.h"

#ifndef TRAJBENCH_TEST_VERSION
#error "TRAJBENCH_TEST_VERSION must be defined"
#endif

namespace {

class VersionedSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "versioned-solver";
    m.version = TRAJBENCH_TEST_VERSION;
    m.description = "returns the initial point (versioned key tests)";
    return m;
  }
  explicit VersionedSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    result->z.resize(nlp.dims().n);
    nlp.InitialPoint(result->z.data());
    result->status = trajbench::SolveStatus::kIterationLimit;
    result->native_message =
        "returns the initial point, version " TRAJBENCH_TEST_VERSION;
  }
};

}  // namespace

TRAJBENCH_PLUGIN(VersionedSolver);
