// The problem's own default guess (ProblemInfo::guess_times, guess_states,
// guess_controls: key frames from the problem's source, linearly
// interpolated), or the straight line between the boundary states with zero
// controls where the problem gives none (trajbench::DefaultGuess). A free
// final time is guessed as ProblemInfo::final_time.
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

class DefaultInitializer final : public InitializerBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "default";
    m.version = "1.0";
    m.description =
        "the problem's default guess (its key frames, else the straight line)";
    return m;
  }
  explicit DefaultInitializer(const Options&) {}

 protected:
  Trajectory DoInitialize(const Problem& problem, const Grid& grid,
                          InitializerReport*) override {
    const ProblemInfo& info = problem.info();
    return DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  }
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::DefaultInitializer);
