// A problem whose dynamics return NaN everywhere: a real solver (Ipopt)
// cannot evaluate the NLP, and the run must be recorded as eval_error. And
// one whose constructor crashes: reading a suite that names it must end in
// a message naming it, never in a crashed runner.
#include <signal.h>

#include <cmath>

#include "trajbench/plugin.h"
#include "trajbench/problem_model.h"

namespace {

class NanDynamics {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "nan-dynamics";
    m.version = "0.0";
    m.description = "a double integrator whose dynamics are NaN";
    return m;
  }
  explicit NanDynamics(const trajbench::Options&) {}

  trajbench::ProblemInfo Info() const {
    trajbench::ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "v"};
    info.state_units = {"m", "m/s"};
    info.control_names = {"u"};
    info.control_units = {"m/s^2"};
    info.final_time = 1;
    info.x_lower = {-trajbench::kInfinity, -trajbench::kInfinity};
    info.x_upper = {trajbench::kInfinity, trajbench::kInfinity};
    info.u_lower = {-trajbench::kInfinity};
    info.u_upper = {trajbench::kInfinity};
    info.x0_lower = info.x0_upper = {0.0, 0.0};
    info.xf_lower = info.xf_upper = {1.0, 0.0};
    info.default_intervals = 10;
    return info;
  }

  template <class S>
  trajbench::Vec<S, 2> Dynamics(const S&, const trajbench::Vec<S, 2>& x,
                                const trajbench::Vec<S, 1>& u) const {
    return trajbench::Vec<S, 2>(x(1) * S(NAN), u(0));
  }
  template <class S>
  S RunningCost(const S&, const trajbench::Vec<S, 2>&,
                const trajbench::Vec<S, 1>& u) const {
    return u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const trajbench::Vec<S, 2>&) const {
    return S(0.0);
  }
  bool AnalyticSolution(double, double*, double*) const { return false; }
};

class CrashInConstructor : public NanDynamics {
 public:
  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m = NanDynamics::Meta();
    m.name = "crash-in-constructor";
    m.description = "a problem whose constructor crashes (SIGSEGV)";
    return m;
  }
  explicit CrashInConstructor(const trajbench::Options& o) : NanDynamics(o) {
    raise(SIGSEGV);
  }
};

}  // namespace

TRAJBENCH_PLUGIN(trajbench::OcpProblem<NanDynamics>,
                 trajbench::OcpProblem<CrashInConstructor>);
