// Double integrator, minimum energy ("block move"): Kelly 2017, section 2;
// problems/README.md, entry D1.
//
//   x' = v, v' = u, t in [0, T], x(0) = v(0) = 0, x(T) = d, v(T) = 0,
//   J = int_0^T u^2 dt.
//
// Analytic optimum: u = 6 d (T - 2t) / T^3, x = d t^2 (3T - 2t) / T^3,
// v = 6 d t (T - t) / T^3, J* = 12 d^2 / T^3 (= 12 for d = T = 1).
#ifndef TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_H_
#define TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_H_

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class DoubleIntegrator {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "double-integrator";
    m.version = "1.0";
    m.description = "rest-to-rest block move, minimum int u^2 (Kelly 2017)";
    m.options = {
        {"distance", OptionType::kDouble, "1", "d: x(T) = d, metres", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "1",
         .description = "T, seconds",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit DoubleIntegrator(const Options& p)
      : d_(p.GetDouble("distance")), T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "v"};
    info.state_units = {"m", "m/s"};
    info.control_names = {"u"};
    info.control_units = {"m/s^2"};
    info.final_time = T_;
    info.x_lower = {-kInfinity, -kInfinity};
    info.x_upper = {kInfinity, kInfinity};
    info.u_lower = {-kInfinity};
    info.u_upper = {kInfinity};
    info.x0_lower = info.x0_upper = {0.0, 0.0};
    info.xf_lower = info.xf_upper = {d_, 0.0};
    info.default_intervals = 20;
    info.has_reference = true;
    info.reference.objective = 12 * d_ * d_ / (T_ * T_ * T_);
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source = "J* = 12 d^2 / T^3 (Kelly 2017, section 2)";
    info.reference.tolerance = 1e-12;
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return Vec<S, 2>(x(1), u(0));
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

  bool AnalyticSolution(double t, double* x, double* u) const {
    const double T3 = T_ * T_ * T_;
    x[0] = d_ * t * t * (3 * T_ - 2 * t) / T3;
    x[1] = 6 * d_ * t * (T_ - t) / T3;
    u[0] = 6 * d_ * (T_ - 2 * t) / T3;
    return true;
  }

 private:
  double d_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_DOUBLE_INTEGRATOR_H_
