// The kinematic car (Pepy, Lambert and Mounier 2006):
// problems/README.md, entry A2.
//
//   x = (p_x, p_y, theta), u = (v, s): forward speed and steering angle,
//   x' = (v cos theta, v sin theta, (v / L) tan s), L = 1 m,
//   x(0) = 0, T = 5 s fixed, x(T) free, target xbar = (3, 2, pi/2),
//   J = 1/2 |x(T) - xbar|^2 + (r/2) int_0^T (v^2 + s^2) dt, r = 1e-2.
// No constraints by default (single shooting with gradient descent applies);
// tan s is singular at |s| = pi/2, where an evaluation is an evaluation
// error. Parameter steer_limit (default none) adds |s| <= steer_limit.
// Reference: COMPUTED by this project (none published), and only for the
// variant steer_limit = pi/4 (the steering bound of problems/README.md 16a).
// The default problem has no minimizer: the cost of steering is r/2 s^2,
// bounded for |s| < pi/2, while the yaw rate (v/L) tan s is not, so the car can
// turn in an arbitrarily short time at vanishing cost. Its infimum is a
// straight drive of length d = sqrt(13)/1.002 between two instant turns, 0.001
// d^2 + (sqrt(13) - d)^2 / 2 = 0.012975, and Hermite-Simpson approaches it from
// above by steering near pi/2 at the interval midpoints (0.015874, 0.014660,
// 0.013709 at N = 25, 50, 200; the knot steering stays below 0.06 rad while
// theta turns by pi/2).
#ifndef TRAJBENCH_PROBLEMS_KINEMATIC_CAR_H_
#define TRAJBENCH_PROBLEMS_KINEMATIC_CAR_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class KinematicCar {
 public:
  static constexpr int kStates = 3;
  static constexpr int kControls = 2;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "kinematic-car";
    m.version = "1.0";
    m.description = "kinematic car, 1/2 |x(T) - xbar|^2 + r/2 int (v^2 + s^2)";
    m.options = {
        {"wheelbase", OptionType::kDouble, "1", "L, m", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "5",
         .description = "T, s",
         .minimum = 0,
         .minimum_open = true},
        {"target_x", OptionType::kDouble, "3", "xbar_1, m", {}},
        {"target_y", OptionType::kDouble, "2", "xbar_2, m", {}},
        {"target_theta",
         OptionType::kDouble,
         "1.5707963267948966",
         "xbar_3, rad",
         {}},
        {"r", OptionType::kDouble, "1e-2", "control regularization", {}},
        {.name = "steer_limit",
         .type = OptionType::kDouble,
         .default_value = "inf",
         .description = "|s| <= steer_limit, rad (inf: none)",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit KinematicCar(const Options& p)
      : L_(p.GetDouble("wheelbase")),
        T_(p.GetDouble("duration")),
        target_{p.GetDouble("target_x"), p.GetDouble("target_y"),
                p.GetDouble("target_theta")},
        r_(p.GetDouble("r")),
        steer_limit_(p.GetDouble("steer_limit")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"px", "py", "theta"};
    info.state_units = {"m", "m", "rad"};
    info.control_names = {"v", "s"};
    info.control_units = {"m/s", "rad"};
    info.final_time = T_;
    info.x_lower.assign(3, -kInfinity);
    info.x_upper.assign(3, kInfinity);
    info.u_lower = {-kInfinity, -steer_limit_};
    info.u_upper = {kInfinity, steer_limit_};
    info.x0_lower = info.x0_upper = {0, 0, 0};
    info.xf_lower.assign(3, -kInfinity);
    info.xf_upper.assign(3, kInfinity);
    info.default_intervals = 50;
    const bool quarter_pi_variant = L_ == 1 && T_ == 5 && target_[0] == 3 &&
                                    target_[1] == 2 && target_[2] == M_PI / 2 &&
                                    r_ == 1e-2 && steer_limit_ == M_PI / 4;
    if (quarter_pi_variant) {
      info.has_reference = true;
      info.reference.objective = 0.018813;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source =
          "computed: Hermite-Simpson + Ipopt (tol 1e-12), N = 50-400 -> "
          "0.0188105-0.0188146 (the bound on s is active: irregular)";
      info.reference.tolerance = 1e-4;
    }
    return info;
  }

  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 2>& u) const {
    using std::cos;
    using std::sin;
    using std::tan;
    return Vec<S, 3>(u(0) * cos(x(2)), u(0) * sin(x(2)), u(0) / L_ * tan(u(1)));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 2>& u) const {
    return 0.5 * r_ * (u(0) * u(0) + u(1) * u(1));
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 3>& x) const {
    S j = S(0.0);
    for (int i = 0; i < 3; ++i)
      j += 0.5 * (x(i) - target_[i]) * (x(i) - target_[i]);
    return j;
  }

 private:
  double L_, T_;
  double target_[3];
  double r_, steer_limit_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_KINEMATIC_CAR_H_
