// The straight-line initial guess (Kelly 2017, section 5; OptimTraj's
// default): states linear in time between the boundary states, controls
// zero. The boundary states come from the initial and final conditions
// (BoundaryGuess in problem.h says how free components are filled).
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

class LinearInitializer final : public InitializerBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "linear";
    m.version = "1.0";
    m.description = "straight line between the boundary states, zero controls";
    return m;
  }
  explicit LinearInitializer(const Options&) {}

 protected:
  Trajectory DoInitialize(const Problem& problem, const Grid& grid,
                          InitializerReport*) override {
    ProblemInfo info = problem.info();
    // Ignore the problem's key frames: this initializer is the straight line.
    info.guess_times.clear();
    info.guess_states.clear();
    info.guess_controls.clear();
    return DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  }
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::LinearInitializer);
