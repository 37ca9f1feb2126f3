// Single pendulum swing-up: OptimTraj demo/simplePendulum (MAIN.m,
// dynamics.m); problems/README.md, entry 13.
//
//   q'' = -c q' - k sin q + u, k = 1, c = 0.1 (normalized),
//   |q| <= 2 pi, |u| <= 5, (q, q')(0) = 0, (q, q')(tf) = (pi, 0),
//   tf free in [0.5, 2.5], J = int_0^tf u^2 dt.
// Reference COMPUTED (problems/README.md): J* ~ 8.802484 at tf* = 2.5 (the
// upper bound is active; HS 8.8024872 at N = 20, 8.8024843 at N = 40).
#ifndef TRAJBENCH_PROBLEMS_PENDULUM_SWINGUP_H_
#define TRAJBENCH_PROBLEMS_PENDULUM_SWINGUP_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class PendulumSwingup {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "pendulum-swingup";
    m.version = "1.0";
    m.description = "pendulum swing-up, min int u^2, tf in [0.5, 2.5]";
    m.options = {
        {"k", OptionType::kDouble, "1", "normalized gravity", {}},
        {"c", OptionType::kDouble, "0.1", "normalized damping", {}},
        {"max_torque", OptionType::kDouble, "5", "|u| bound", {}},
        {"tf_min", OptionType::kDouble, "0.5", "lower bound of tf", {}},
        {"tf_max", OptionType::kDouble, "2.5", "upper bound of tf", {}},
    };
    return m;
  }

  explicit PendulumSwingup(const Options& p)
      : k_(p.GetDouble("k")),
        c_(p.GetDouble("c")),
        u_max_(p.GetDouble("max_torque")),
        tf_min_(p.GetDouble("tf_min")),
        tf_max_(p.GetDouble("tf_max")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"q", "dq"};
    info.state_units = {"rad", "rad/s"};
    info.control_names = {"u"};
    info.control_units = {"1/s^2"};
    info.free_final_time = true;
    info.final_time = 1.0;  // Source guess: time [0, 1].
    info.final_time_min = tf_min_;
    info.final_time_max = tf_max_;
    info.x_lower = {-2 * M_PI, -kInfinity};
    info.x_upper = {2 * M_PI, kInfinity};
    info.u_lower = {-u_max_};
    info.u_upper = {u_max_};
    info.x0_lower = info.x0_upper = {0.0, 0.0};
    info.xf_lower = info.xf_upper = {M_PI, 0.0};
    info.default_intervals = 40;
    // Source guess: q linear 0 -> pi, q' = pi constant, u = 0.
    info.guess_times = {0.0, 1.0};
    info.guess_states = {0.0, M_PI, M_PI, M_PI};
    info.guess_controls = {0.0, 0.0};
    const bool defaults =
        k_ == 1 && c_ == 0.1 && u_max_ == 5 && tf_min_ == 0.5 && tf_max_ == 2.5;
    if (defaults) {
      info.has_reference = true;
      info.reference.objective = 8.802484;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source =
          "separated Hermite-Simpson, 8.8024872 (N = 20), 8.8024843 (N = 40), "
          "tf* = 2.5 on its bound (problems/README.md s.13)";
      // Quoted to 7 digits, N = 40 value; about 1e-7 relative.
      info.reference.tolerance = 2e-7;
    }
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::sin;
    return Vec<S, 2>(x(1), -c_ * x(1) - k_ * sin(x(0)) + u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>&, const Vec<S, 1>& u) const {
    return u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 2>& x) const {
    (void)x;
    return S(0.0);
  }

 private:
  double k_, c_, u_max_, tf_min_, tf_max_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_PENDULUM_SWINGUP_H_
