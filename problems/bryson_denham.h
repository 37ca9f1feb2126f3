// Bryson-Denham, the state-constrained double integrator: Bryson & Ho 1975,
// pp. 120-123; problems/README.md, entry D3.
//
//   x' = v, v' = u, t in [0, 1] fixed,
//   x(0) = 0, v(0) = 1, x(1) = 0, v(1) = -1,
//   path constraint c = x - l <= 0 (l = 1/9; second-order state constraint),
//   J = 1/2 int_0^1 u^2 dt.
//
// Analytic optimum (closed form of danielrherber/optimal-control-direct-
// method-examples, BrysonDenham_Solution_*.m), three regimes:
//   0 < l <= 1/6: boundary arc x = l on [3l, 1 - 3l], J* = 4 / (9 l) (= 4);
//   1/6 <= l <= 1/4: touch point at t = 1/2, J* = 8 (12 l^2 - 6 l + 1);
//   l >= 1/4: constraint inactive, u = -2, x = t (1 - t), J* = 2.
// The control has kinks at the junctions and the costate jumps, so the
// discretization error is not O(h^4) unless the junctions fall on knots
// (N a multiple of 3 for l = 1/9, where the optimum is piecewise cubic in x
// and Hermite-Simpson represents it exactly).
#ifndef TRAJBENCH_PROBLEMS_BRYSON_DENHAM_H_
#define TRAJBENCH_PROBLEMS_BRYSON_DENHAM_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class BrysonDenham {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;
  static constexpr int kPath = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "bryson-denham";
    m.version = "1.0";
    m.description = "double integrator with x <= l (Bryson & Ho 1975), J* = 4";
    m.options = {
        {.name = "limit",
         .type = OptionType::kDouble,
         .default_value = "0.111111111111111111",
         .description = "l: path constraint x(t) <= l (default 1/9)",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit BrysonDenham(const Options& p) : l_(p.GetDouble("limit")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "v"};
    info.state_units = {"m", "m/s"};
    info.control_names = {"u"};
    info.control_units = {"m/s^2"};
    info.num_path = 1;
    info.final_time = 1.0;
    info.x_lower = {-kInfinity, -kInfinity};
    info.x_upper = {kInfinity, kInfinity};
    info.u_lower = {-kInfinity};
    info.u_upper = {kInfinity};
    info.x0_lower = info.x0_upper = {0.0, 1.0};
    info.xf_lower = info.xf_upper = {0.0, -1.0};
    // N = 30: the junctions 1/3 and 2/3 of the default l fall on knots.
    info.default_intervals = 30;
    // Default guess (PSOPT bryson_denham.cxx): x = 0, v linear 1 -> -1,
    // u = 0: the straight line between the boundary states, so no key frames.
    info.has_reference = true;
    info.reference.objective = Optimum();
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source =
        "Bryson & Ho 1975 closed form: J* = 4/(9l) for l <= 1/6 "
        "(problems/README.md D3; PSOPT 3.999539 at 50 Legendre nodes)";
    info.reference.tolerance = 1e-12;
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return Vec<S, 2>(x(1), u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>&, const Vec<S, 1>& u) const {
    return 0.5 * u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 2>& x) const {
    (void)x;
    return S(0.0);
  }
  template <class S>
  Vec<S, 1> PathConstraints(const S&, const Vec<S, 2>& x,
                            const Vec<S, 1>&) const {
    return Vec<S, 1>(x(0) - l_);
  }

  bool AnalyticSolution(double t, double* x, double* u) const {
    // The solution is symmetric: x(t) = x(1 - t), v(t) = -v(1 - t),
    // u(t) = u(1 - t). Evaluate on [0, 1/2] and mirror.
    const bool mirror = t > 0.5;
    const double s = mirror ? 1.0 - t : t;
    double xs, vs, us;
    if (l_ <= 1.0 / 6) {
      const double a = 3 * l_;
      if (s < a) {
        const double r = 1 - s / a;
        xs = l_ * (1 - r * r * r);
        vs = r * r;
        us = -(2 / a) * r;
      } else {
        xs = l_;
        vs = 0;
        us = 0;
      }
    } else if (l_ <= 0.25) {
      // u = -8(1 - 3l) + 24(1 - 4l) s on [0, 1/2], from x(0) = 0, v(0) = 1.
      const double u0 = -8 * (1 - 3 * l_), u1 = 24 * (1 - 4 * l_);
      us = u0 + u1 * s;
      vs = 1 + u0 * s + u1 * s * s / 2;
      xs = s + u0 * s * s / 2 + u1 * s * s * s / 6;
    } else {
      us = -2;
      vs = 1 - 2 * s;
      xs = s * (1 - s);
    }
    x[0] = xs;
    x[1] = mirror ? -vs : vs;
    u[0] = us;
    return true;
  }

 private:
  double Optimum() const {
    if (l_ <= 1.0 / 6) return 4 / (9 * l_);
    if (l_ <= 0.25) return 8 * (12 * l_ * l_ - 6 * l_ + 1);
    return 2.0;
  }

  double l_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_BRYSON_DENHAM_H_
