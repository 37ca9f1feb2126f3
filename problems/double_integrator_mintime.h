// Double integrator, minimum time (bang-bang): CTDirect.jl
// test/problems/double_integrator.jl::double_integrator_mintf;
// problems/README.md, entry D2.
//
//   x' = v, v' = u, |u| <= a (a = 1), x(0) = v(0) = 0, x(tf) = d (= 1),
//   v(tf) = 0, tf free (CTDirect: tf >= 0.05), J = tf.
// Analytic: u = +a on [0, tf/2], -a after; tf* = 2 sqrt(d / a) (= 2),
//   x = a t^2 / 2 for t <= tf/2, d - a (tf - t)^2 / 2 after.
// One switch at tf/2: on a uniform mesh with an even N it falls on a knot.
#ifndef TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_MINTIME_H_
#define TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_MINTIME_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class DoubleIntegratorMinTime {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "double-integrator-mintime";
    m.version = "1.0";
    m.description = "rest-to-rest minimum time, |u| <= a: bang-bang";
    m.options = {
        {.name = "distance",
         .type = OptionType::kDouble,
         .default_value = "1",
         .description = "d: x(tf) = d, metres",
         .minimum = 0,
         .minimum_open = true},
        {.name = "max_accel",
         .type = OptionType::kDouble,
         .default_value = "1",
         .description = "a: |u| <= a, m/s^2",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit DoubleIntegratorMinTime(const Options& p)
      : d_(p.GetDouble("distance")), a_(p.GetDouble("max_accel")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "v"};
    info.state_units = {"m", "m/s"};
    info.control_names = {"u"};
    info.control_units = {"m/s^2"};
    info.free_final_time = true;
    info.final_time = 1.0;       // Guess (Dymos flying robot: duration 1).
    info.final_time_min = 0.05;  // CTDirect.
    info.final_time_max = kInfinity;
    info.x_lower = {-kInfinity, -kInfinity};
    info.x_upper = {kInfinity, kInfinity};
    info.u_lower = {-a_};
    info.u_upper = {a_};
    info.x0_lower = info.x0_upper = {0.0, 0.0};
    info.xf_lower = info.xf_upper = {d_, 0.0};
    info.default_intervals = 20;
    // Default guess: the Dymos flying robot's per axis (problems/README.md D2;
    // CTDirect's package default is UNVERIFIED): x linear 0 -> d, v = 0,
    // u linear a -> -a, duration 1.
    info.guess_times = {0.0, 1.0};
    info.guess_states = {0.0, 0.0, d_, 0.0};
    info.guess_controls = {a_, -a_};
    info.has_reference = true;
    info.reference.objective = 2 * std::sqrt(d_ / a_);
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source =
        "tf* = 2 sqrt(d/a) (problems/README.md D2; CTDirect mintf 2.0)";
    info.reference.tolerance = 1e-12;
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return Vec<S, 2>(x(1), u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  template <class S>
  S TerminalCost(const S& tf, const Vec<S, 2>& x) const {
    (void)x;
    return tf;
  }

  bool AnalyticSolution(double t, double* x, double* u) const {
    const double tf = 2 * std::sqrt(d_ / a_);
    if (t <= tf / 2) {
      x[0] = a_ * t * t / 2;
      x[1] = a_ * t;
      u[0] = a_;
    } else {
      x[0] = d_ - a_ * (tf - t) * (tf - t) / 2;
      x[1] = a_ * (tf - t);
      u[0] = -a_;
    }
    return true;
  }

 private:
  double d_, a_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_MINTIME_H_
