// Brachistochrone: Bryson & Ho 1975; problems/README.md, entry 4, in
// its two sourced versions (parameter `version`):
//   dymos (default; dymos/examples/brachistochrone, y up):
//     x' = v sin theta, y' = -v cos theta, v' = g cos theta, g = 9.80665,
//     (x, y, v)(0) = (0, 10, 0), x(tf) = 10, y(tf) = 5, v(tf) free,
//     theta in [0.01, 179.9] degrees, tf in [0.5, 10];
//   psopt (PSOPT examples/brac1, y down):
//     x' = v sin theta, y' = v cos theta, v' = g cos theta, g = 9.8,
//     (x, y, v)(0) = 0, x(tf) = 2, y(tf) = 2, states in [0, 20],
//     theta in [0, 2 pi], tf in [0, 10].
// J = tf. Analytic: the cycloid x = R (phi - sin phi), drop = R (1 - cos phi)
// with phi = w t, w = sqrt(g / R); phi_f solves (phi - sin phi) /
// (1 - cos phi) = dx / dy, tf* = phi_f / w; theta = phi / 2 and
// v = 2 sqrt(g R) sin(phi / 2) along it. tf* = 1.80160312245 (dymos),
// 0.824759143157 (psopt).
#ifndef TRAJBENCH_PROBLEMS_BRACHISTOCHRONE_H_
#define TRAJBENCH_PROBLEMS_BRACHISTOCHRONE_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class Brachistochrone {
 public:
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "brachistochrone";
    m.version = "1.0";
    m.description = "brachistochrone, minimum time; cycloid analytic";
    m.options = {
        {"version",
         OptionType::kString,
         "dymos",
         "dymos: (0, 10) -> (10, 5), y up; psopt: (0, 0) -> (2, 2), y down",
         {"dymos", "psopt"}},
    };
    return m;
  }

  explicit Brachistochrone(const Options& p)
      : psopt_(p.GetString("version") == "psopt") {
    g_ = psopt_ ? 9.8 : 9.80665;
    x0_ = 0;
    y0_ = psopt_ ? 0 : 10;
    xf_ = psopt_ ? 2 : 10;
    yf_ = psopt_ ? 2 : 5;
    const double dx = xf_ - x0_, dy = std::abs(yf_ - y0_);
    // (phi - sin phi) / (1 - cos phi) increases from 0 to infinity on
    // (0, 2 pi): bisection.
    double lo = 1e-9, hi = 2 * M_PI - 1e-9;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      const double r = (mid - std::sin(mid)) / (1 - std::cos(mid));
      (r < dx / dy ? lo : hi) = mid;
    }
    phi_f_ = 0.5 * (lo + hi);
    R_ = dy / (1 - std::cos(phi_f_));
    w_ = std::sqrt(g_ / R_);
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "y", "v"};
    info.state_units = {"m", "m", "m/s"};
    info.control_names = {"theta"};
    info.control_units = {"rad"};
    info.free_final_time = true;
    info.final_time = 2.0;  // Both sources guess a duration of 2.
    if (psopt_) {
      info.final_time_min = 0.0;
      info.final_time_max = 10.0;
      info.x_lower.assign(3, 0.0);
      info.x_upper.assign(3, 20.0);
      info.u_lower = {0.0};
      info.u_upper = {2 * M_PI};
      // PSOPT guess: x, y, v linear 0 -> 1, theta = 1.
      info.guess_times = {0.0, 1.0};
      info.guess_states = {0, 0, 0, 1, 1, 1};
      info.guess_controls = {1, 1};
    } else {
      info.final_time_min = 0.5;
      info.final_time_max = 10.0;
      info.x_lower.assign(3, -kInfinity);
      info.x_upper.assign(3, kInfinity);
      info.u_lower = {0.01 * M_PI / 180};
      info.u_upper = {179.9 * M_PI / 180};
      // Dymos guess: x [0, 10], y [10, 5], v [0, 9.9], theta 5 -> 100 deg.
      info.guess_times = {0.0, 1.0};
      info.guess_states = {0, 10, 0, 10, 5, 9.9};
      info.guess_controls = {5 * M_PI / 180, 100 * M_PI / 180};
    }
    info.x0_lower = info.x0_upper = {x0_, y0_, 0.0};
    info.xf_lower = {xf_, yf_, psopt_ ? 0.0 : -kInfinity};
    info.xf_upper = {xf_, yf_, psopt_ ? 20.0 : kInfinity};
    info.default_intervals = 20;
    info.has_reference = true;
    info.reference.objective = phi_f_ / w_;
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source =
        psopt_
            ? "cycloid, tf* = phi_f sqrt(R/g) (problems/README.md s.4; PSOPT "
              "0.8247591)"
            : "cycloid, tf* = phi_f sqrt(R/g) (problems/README.md s.4; Dymos "
              "1.8016)";
    info.reference.tolerance = 1e-11;
    return info;
  }

  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    const S c = cos(u(0));
    return Vec<S, 3>(x(2) * sin(u(0)), (psopt_ ? 1.0 : -1.0) * x(2) * c,
                     g_ * c);
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  template <class S>
  S TerminalCost(const S& tf, const Vec<S, 3>& x) const {
    (void)x;
    return tf;
  }

  bool AnalyticSolution(double t, double* x, double* u) const {
    const double phi = w_ * t;
    const double drop = R_ * (1 - std::cos(phi));
    x[0] = x0_ + R_ * (phi - std::sin(phi));
    x[1] = psopt_ ? y0_ + drop : y0_ - drop;
    x[2] = 2 * std::sqrt(g_ * R_) * std::sin(phi / 2);
    u[0] = phi / 2;
    return true;
  }

 private:
  bool psopt_;
  double g_, x0_, y0_, xf_, yf_;
  double phi_f_, R_, w_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_BRACHISTOCHRONE_H_
