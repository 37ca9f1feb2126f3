// An initializer that holds the initial state over the whole horizon, with
// zero controls: the smallest useful out-of-tree plugin.
#include <trajbench/plugin.h>

class ExampleHold final : public trajbench::InitializerBase {
 public:
  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "example-hold";
    m.version = "0.1";
    m.description = "holds x(t_0) over the horizon, zero controls";
    return m;
  }
  explicit ExampleHold(const trajbench::Options&) {}

 protected:
  trajbench::Trajectory DoInitialize(const trajbench::Problem& problem,
                                     const trajbench::Grid& grid,
                                     trajbench::InitializerReport*) override {
    const trajbench::ProblemInfo& info = problem.info();
    std::vector<double> x0, xf;
    trajbench::BoundaryGuess(info, &x0, &xf);
    trajbench::Trajectory g;
    g.nx = info.nx();
    g.nu = info.nu();
    g.t = grid.Times(info.initial_time, info.final_time);
    for (size_t k = 0; k < g.t.size(); ++k) {
      g.x.insert(g.x.end(), x0.begin(), x0.end());
      g.u.insert(g.u.end(), info.nu(), 0.0);
    }
    return g;
  }
};

TRAJBENCH_PLUGIN(ExampleHold);
