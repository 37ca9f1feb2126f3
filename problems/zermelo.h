// Zermelo's navigation problem, Betts' test set zrml01 (zrmlin.f,
// zrmlde.f; "Example 1, p. 77 in Bryson & Ho"): problems/README.md
// section 5.
//
//   x' = V cos theta + k y = cos theta - y, y' = V sin theta = sin theta
//   (boat speed V = 1, current k y with k = -1),
//   (x, y)(0) = (3.5, -1.8), (x, y)(tf) = (0, 0), tf free (>= 0, guess 5),
//   J = tf.
// Analytic (PMP): lambda_x is constant and lambda_y' = lambda_x, so
// tan theta = s0 + t with theta in (pi/2, 3 pi/2); with s = s0 + t,
//   y(t) = y0 - (sqrt(1 + s^2) - sqrt(1 + s0^2)),
//   x(t) = x0 - (asinh s - asinh s0) - (y0 + sqrt(1 + s0^2)) t
//          + F(s) - F(s0),  F(s) = (s sqrt(1 + s^2) + asinh s) / 2,
// and x(tf) = y(tf) = 0 fix (s0, tf), solved here by Newton's method:
// tf* = 5.26493206591 (theta0 = 105.51 deg). problems/README.md: computed
// independently, no published number for this data (UNVERIFIED against
// Betts' own table); with Bryson & Ho's (3.66, -1.86) the same computation
// gives 5.45786526 against their 5.46.
#ifndef TRAJBENCH_PROBLEMS_ZERMELO_H_
#define TRAJBENCH_PROBLEMS_ZERMELO_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class Zermelo {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "zermelo";
    m.version = "1.0";
    m.description = "Zermelo navigation in a linear current, minimum time";
    m.options = {
        {"x0", OptionType::kDouble, "3.5", "x(0)", {}},
        {"y0", OptionType::kDouble, "-1.8", "y(0)", {}},
    };
    return m;
  }

  explicit Zermelo(const Options& p)
      : x0_(p.GetDouble("x0")), y0_(p.GetDouble("y0")) {
    solved_ = SolvePmp();
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "y"};
    info.state_units = {"-", "-"};
    info.control_names = {"theta"};
    info.control_units = {"rad"};
    info.free_final_time = true;
    info.final_time = 5.0;  // zrmlin.f guess.
    // |y'| = |sin theta| <= 1: no path reaches y = 0 before |y0|.
    info.final_time_min = std::abs(y0_);
    info.final_time_max = kInfinity;
    info.x_lower.assign(2, -kInfinity);
    info.x_upper.assign(2, kInfinity);
    // theta is free: Newton steps on the exact Hessian may end at theta*
    // + 2 pi j (the same path). Bounding it to [0, 2 pi] (the optimum's
    // (pi/2, 3 pi/2) inside) made Ipopt stop at other local minima (loops,
    // t_f 1.7..2.1 times t_f*) at N = 20..80 from both guesses.
    info.u_lower = {-kInfinity};
    info.u_upper = {kInfinity};
    info.x0_lower = info.x0_upper = {x0_, y0_};
    info.xf_lower = info.xf_upper = {0.0, 0.0};
    info.default_intervals = 40;
    // zrmlin.f: linear states, theta = 3.14 * 2/3 constant, tf = 5.
    info.guess_times = {0.0, 1.0};
    info.guess_states = {x0_, y0_, 0.0, 0.0};
    info.guess_controls = {3.14 * 2 / 3, 3.14 * 2 / 3};
    if (solved_) {
      info.has_reference = true;
      info.reference.objective = tf_;
      info.reference.kind = ReferenceKind::kAnalytic;
      info.reference.source =
          "PMP extremal tan theta = s0 + t, solved by Newton "
          "(problems/README.md "
          "s.5: 5.26493206591; UNVERIFIED against Betts' table)";
      info.reference.tolerance = 1e-11;
    }
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    return Vec<S, 2>(cos(u(0)) - x(1), sin(u(0)));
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
    if (!solved_) return false;
    State(s0_, t, &x[0], &x[1]);
    u[0] = std::atan(s0_ + t) + M_PI;  // theta in (pi/2, 3 pi/2).
    return true;
  }

 private:
  void State(double s0, double t, double* x, double* y) const {
    const double s = s0 + t;
    const double r = std::sqrt(1 + s * s), r0 = std::sqrt(1 + s0 * s0);
    auto F = [](double v) {
      return 0.5 * (v * std::sqrt(1 + v * v) + std::asinh(v));
    };
    *y = y0_ - (r - r0);
    *x = x0_ - (std::asinh(s) - std::asinh(s0)) - (y0_ + r0) * t + F(s) - F(s0);
  }

  // Newton on (s0, tf) for x(tf) = y(tf) = 0, from theta0 = 105.5 deg and
  // tf = 5.26 (problems/README.md's extremal for the default data).
  bool SolvePmp() {
    double s0 = std::tan(105.5 * M_PI / 180), tf = 5.26;
    for (int it = 0; it < 50; ++it) {
      double x, y;
      State(s0, tf, &x, &y);
      if (std::hypot(x, y) < 1e-14) {
        s0_ = s0;
        tf_ = tf;
        return tf > 0;
      }
      const double e = 1e-7;
      double xs, ys, xt, yt;
      State(s0 + e, tf, &xs, &ys);
      State(s0, tf + e, &xt, &yt);
      const double a = (xs - x) / e, b = (xt - x) / e, c = (ys - y) / e,
                   d = (yt - y) / e;
      const double det = a * d - b * c;
      if (!std::isfinite(det) || det == 0) return false;
      s0 -= (d * x - b * y) / det;
      tf -= (a * y - c * x) / det;
    }
    return false;
  }

  double x0_, y0_;
  bool solved_ = false;
  double s0_ = 0, tf_ = 0;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_ZERMELO_H_
