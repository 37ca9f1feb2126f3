// Scalar LQR: problems/README.md, entry C1.
//
//   x' = u, x(0) = x0 (= 1), t in [0, T] (T = 1), x(T) free,
//   J = 1/2 int_0^T (x^2 + u^2) dt.
//
// Analytic optimum from the Riccati solution p(t) = tanh(T - t), u = -p x:
//   x*(t) = x0 cosh(T - t) / cosh(T), u*(t) = -x0 sinh(T - t) / cosh(T),
//   J* = x0^2 tanh(T) / 2 (= 0.380797077977882 for x0 = T = 1).
// Smooth, so Hermite-Simpson's error is O(h^4): a convergence-order probe.
#ifndef TRAJBENCH_PROBLEMS_LQR_SCALAR_H_
#define TRAJBENCH_PROBLEMS_LQR_SCALAR_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class LqrScalar {
 public:
  static constexpr int kStates = 1;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "lqr-scalar";
    m.version = "1.0";
    m.description = "x' = u, min 1/2 int (x^2 + u^2); cosh/sinh optimum";
    m.options = {
        {"x0", OptionType::kDouble, "1", "initial state x(0)", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "1",
         .description = "T, seconds",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit LqrScalar(const Options& p)
      : x0_(p.GetDouble("x0")), T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x"};
    info.state_units = {"-"};
    info.control_names = {"u"};
    info.control_units = {"1/s"};
    info.final_time = T_;
    info.x_lower = {-kInfinity};
    info.x_upper = {kInfinity};
    info.u_lower = {-kInfinity};
    info.u_upper = {kInfinity};
    info.x0_lower = info.x0_upper = {x0_};
    info.xf_lower = {-kInfinity};
    info.xf_upper = {kInfinity};
    info.default_intervals = 20;
    info.has_reference = true;
    info.reference.objective = x0_ * x0_ * std::tanh(T_) / 2;
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source =
        "J* = x0^2 tanh(T) / 2, Riccati p = tanh(T - t) (problems/README.md "
        "C1)";
    info.reference.tolerance = 1e-12;
    return info;
  }

  template <class S>
  Vec<S, 1> Dynamics(const S&, const Vec<S, 1>&, const Vec<S, 1>& u) const {
    return Vec<S, 1>(u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 1>& x, const Vec<S, 1>& u) const {
    return 0.5 * (x(0) * x(0) + u(0) * u(0));
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 1>& x) const {
    (void)x;
    return S(0.0);
  }

  bool AnalyticSolution(double t, double* x, double* u) const {
    x[0] = x0_ * std::cosh(T_ - t) / std::cosh(T_);
    u[0] = -x0_ * std::sinh(T_ - t) / std::cosh(T_);
    return true;
  }

 private:
  double x0_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_LQR_SCALAR_H_
