// A marionette: Newton's second law for a planar chain of point masses on
// stiff springs, driven by its handle (the puppet string), the case for the
// lecture's implicit simulation G_i = M x''_i - F(x_i, u_i) = 0:
// ../shared/problems.md section A3.
//
// n = 10 masses m = 0.05 kg hanging from a handle; consecutive masses (and
// the handle and the first mass) joined by springs of rest length
// l0 = 0.1 m, stiffness k = 500 N/m, damping c = 0.05 N s/m along each
// spring; gravity 9.81 m/s^2. For the spring from a to b, d = p_b - p_a,
// L = |d|, e = d / L:  F_b = -k (L - l0) e - c ((v_b - v_a) . e) e = -F_a.
// State (q_h, p_1..p_n, v_1..v_n): 2 + 2n + 2n = 42 for n = 10; control
// u = q_h' (handle velocity), |u_i| <= 2 m/s; p_i' = v_i,
// v_i' = F_i / m + (0, -g).
// Start at rest hanging straight down from the handle at the origin, in
// static equilibrium (computed here: the spring above mass i carries
// (n - i + 1) m g). Goal at T = 2 s: the lowest mass at (0.4, -1.0), every
// mass at rest, as costs:
//   J = int_0^T |u|^2 dt + w |p_n(T) - p_goal|^2 + w_v sum |v_i(T)|^2,
// w = 1e3, w_v = 10. The stiffest modes have periods of a few hundredths of
// a second (at N = 50, h = 0.04 s, forward Euler and RK4 are unstable,
// backward Euler is not).
// The number of masses is a compile-time size (the SDK's AD is fixed-size):
// Marionette<10> is `marionette`; k, c and T are parameters.
// Reference: COMPUTED by this project (not yet computed).
//
// STATUS: written, not registered in problems.cpp yet. It builds (with
// EIGEN_STACK_ALLOCATION_LIMIT=0: Vec<AD2, 45> is 760 KB, ~3 MB of stack
// per point Hessian) and solves (N = 50: J = 0.0292284, 30 Ipopt
// iterations, 12 s, nearly all in the dense nested-AD point Hessian), but
// the generic derivative tests fail for it: at random configurations the
// accelerations reach k/m * metres = 1e4..1e5, and the central difference's
// rounding error eps |F| / step exceeds their 1e-6 tolerance (errors of
// 1e-6..1e-5 on O(1) entries). It needs a sparse per-spring Hessian and a
// scale-aware derivative check before it can be landed.
#ifndef TRAJBENCH_PROBLEMS_MARIONETTE_H_
#define TRAJBENCH_PROBLEMS_MARIONETTE_H_

#include <cmath>
#include <string>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

template <int kMasses>
class Marionette {
 public:
  static constexpr int kStates = 2 + 4 * kMasses;
  static constexpr int kControls = 2;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "marionette";
    m.version = "1.0";
    m.description = "a chain of " + std::to_string(kMasses) +
                    " masses on stiff springs driven by its handle";
    m.options = {
        {"k", OptionType::kDouble, "500", "spring stiffness, N/m", {}},
        {"c", OptionType::kDouble, "0.05", "spring damping, N s/m", {}},
        {"duration", OptionType::kDouble, "2", "T, s", {}},
    };
    return m;
  }

  explicit Marionette(const Options& p)
      : k_(p.GetDouble("k")),
        c_(p.GetDouble("c")),
        T_(p.GetDouble("duration")) {
    if (!(k_ > 0 && T_ > 0))
      throw OptionError("marionette: k and duration must be positive");
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"qhx", "qhy"};
    for (int i = 1; i <= kMasses; ++i) {
      info.state_names.push_back("p" + std::to_string(i) + "x");
      info.state_names.push_back("p" + std::to_string(i) + "y");
    }
    for (int i = 1; i <= kMasses; ++i) {
      info.state_names.push_back("v" + std::to_string(i) + "x");
      info.state_names.push_back("v" + std::to_string(i) + "y");
    }
    info.state_units.assign(2 + 2 * kMasses, "m");
    info.state_units.resize(kStates, "m/s");
    info.control_names = {"ux", "uy"};
    info.control_units = {"m/s", "m/s"};
    info.final_time = T_;
    info.x_lower.assign(kStates, -kInfinity);
    info.x_upper.assign(kStates, kInfinity);
    info.u_lower.assign(2, -kMaxSpeed);
    info.u_upper.assign(2, kMaxSpeed);
    // Static equilibrium below the handle at the origin, at rest.
    std::vector<double> x0(kStates, 0.0);
    double y = 0;
    for (int i = 1; i <= kMasses; ++i) {
      y -= kRest + (kMasses - i + 1) * kMass * kGravity / k_;
      x0[2 * i + 1] = y;
    }
    info.x0_lower = info.x0_upper = x0;
    info.xf_lower.assign(kStates, -kInfinity);
    info.xf_upper.assign(kStates, kInfinity);
    info.default_intervals = 50;
    // Default guess: the straight line, i.e. hanging still (x(T) is free).
    if (kMasses == 10 && k_ == 500 && c_ == 0.05 && T_ == 2) {
      info.has_reference = true;
      info.reference.objective = kReference;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source = kSource;
      info.reference.tolerance = kTolerance;
    }
    return info;
  }

  template <class S>
  Vec<S, kStates> Dynamics(const S&, const Vec<S, kStates>& x,
                           const Vec<S, 2>& u) const {
    using std::sqrt;
    Vec<S, kStates> f;
    f(0) = u(0);
    f(1) = u(1);
    for (int i = 0; i < 2 * kMasses; ++i) f(2 + i) = x(2 + 2 * kMasses + i);
    for (int i = 0; i < kMasses; ++i) {
      f(2 + 2 * kMasses + 2 * i) = S(0.0);
      f(2 + 2 * kMasses + 2 * i + 1) = S(-kGravity);
    }
    const double inv_m = 1.0 / kMass;
    for (int j = 0; j < kMasses; ++j) {
      // Spring j from a (handle, or mass j - 1) to b = mass j (0-based).
      const int pb = 2 + 2 * j, vb = 2 + 2 * kMasses + 2 * j;
      const S ax = j == 0 ? x(0) : x(pb - 2), ay = j == 0 ? x(1) : x(pb - 1);
      const S avx = j == 0 ? u(0) : x(vb - 2), avy = j == 0 ? u(1) : x(vb - 1);
      const S dx = x(pb) - ax, dy = x(pb + 1) - ay;
      const S len = sqrt(dx * dx + dy * dy);
      const S ex = dx / len, ey = dy / len;
      const S rate = (x(vb) - avx) * ex + (x(vb + 1) - avy) * ey;
      const S tension = k_ * (len - kRest) + c_ * rate;
      const S fx = tension * ex * inv_m, fy = tension * ey * inv_m;
      f(vb) -= fx;
      f(vb + 1) -= fy;
      if (j > 0) {
        f(vb - 2) += fx;
        f(vb - 1) += fy;
      }
    }
    return f;
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, kStates>&, const Vec<S, 2>& u) const {
    return u(0) * u(0) + u(1) * u(1);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, kStates>& x) const {
    const int pn = 2 * kMasses;  // p_n = x(pn), x(pn + 1).
    const S ex = x(pn) - kGoalX, ey = x(pn + 1) - kGoalY;
    S j = kW * (ex * ex + ey * ey);
    for (int i = 0; i < 2 * kMasses; ++i) {
      j += kWv * x(2 + 2 * kMasses + i) * x(2 + 2 * kMasses + i);
    }
    return j;
  }

 private:
  static constexpr double kMass = 0.05, kRest = 0.1, kGravity = 9.81;
  static constexpr double kMaxSpeed = 2.0;
  static constexpr double kGoalX = 0.4, kGoalY = -1.0;
  static constexpr double kW = 1e3, kWv = 10;
  static constexpr double kReference = 0.0;
  static constexpr const char* kSource = "";
  static constexpr double kTolerance = 0.0;

  double k_, c_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_MARIONETTE_H_
