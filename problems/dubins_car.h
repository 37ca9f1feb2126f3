// Dubins reorientation, the kinematic bicycle at constant speed:
// problems/README.md, entry 16a (the analytic variant of A2).
//
//   x' = cos theta, y' = sin theta, theta' = u, |u| <= 1 (v = 1, wheelbase
//   1, |steer| <= pi/4, u = tan(steer)), minimum turning radius R = 1,
//   (x, y, theta)(0) = 0, (x, y, theta)(tf) = (4, 4, pi/2), J = tf free.
// Analytic (Dubins 1957): the shortest word is LSL, a left arc of pi/4, a
// straight segment of 3 sqrt(2), a left arc of pi/4:
//   tf* = pi/2 + 3 sqrt(2) = 5.81343701391.
// Parameter target = uturn gives the second instance of problems/README.md,
// (0, 4, pi): LSL with two half-turns, tf* = pi + 2.
// Bang-singular-bang: the straight segment is a singular arc (u = 0) with
// switches at t = a and tf - a; a direct method's u chatters there.
#ifndef TRAJBENCH_PROBLEMS_DUBINS_CAR_H_
#define TRAJBENCH_PROBLEMS_DUBINS_CAR_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class DubinsCar {
 public:
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "dubins-car";
    m.version = "1.0";
    m.description = "Dubins car, minimum time to (4, 4, pi/2); LSL analytic";
    m.options = {
        {"target",
         OptionType::kString,
         "reorient",
         "reorient: (4, 4, pi/2); uturn: (0, 4, pi)",
         {"reorient", "uturn"}},
    };
    return m;
  }

  explicit DubinsCar(const Options& p)
      : uturn_(p.GetString("target") == "uturn") {
    // LSL: arcs of angle arc_ at u = +1 around the straight segment.
    arc_ = uturn_ ? M_PI / 2 : M_PI / 4;
    straight_ = uturn_ ? 2.0 : 3 * std::sqrt(2.0);
    target_[0] = uturn_ ? 0.0 : 4.0;
    target_[1] = 4.0;
    target_[2] = uturn_ ? M_PI : M_PI / 2;
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "y", "theta"};
    info.state_units = {"m", "m", "rad"};
    info.control_names = {"u"};
    info.control_units = {"rad/s"};
    info.free_final_time = true;
    // Default guess (problems/README.md, suggested): straight line, tf = |dp|.
    info.final_time = std::hypot(target_[0], target_[1]);
    info.final_time_min = 0.0;  // No bounds in the source.
    info.final_time_max = kInfinity;
    info.x_lower.assign(3, -kInfinity);
    info.x_upper.assign(3, kInfinity);
    info.u_lower = {-1.0};
    info.u_upper = {1.0};
    info.x0_lower = info.x0_upper = {0, 0, 0};
    info.xf_lower = info.xf_upper = {target_[0], target_[1], target_[2]};
    info.default_intervals = 40;
    info.has_reference = true;
    info.reference.objective = 2 * arc_ + straight_;
    info.reference.kind = ReferenceKind::kAnalytic;
    info.reference.source =
        uturn_ ? "Dubins 1957, LSL: tf* = pi + 2 (problems/README.md 16a)"
               : "Dubins 1957, LSL: tf* = pi/2 + 3 sqrt(2) (problems/README.md "
                 "16a)";
    info.reference.tolerance = 1e-11;
    return info;
  }

  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    return Vec<S, 3>(cos(x(2)), sin(x(2)), u(0));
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
    const double tf = 2 * arc_ + straight_;
    if (t <= arc_) {  // Left arc around (0, 1).
      x[0] = std::sin(t);
      x[1] = 1 - std::cos(t);
      x[2] = t;
      u[0] = 1;
    } else if (t <= arc_ + straight_) {
      const double s = t - arc_;
      x[0] = std::sin(arc_) + s * std::cos(arc_);
      x[1] = 1 - std::cos(arc_) + s * std::sin(arc_);
      x[2] = arc_;
      u[0] = 0;
    } else {  // Left arc ending at the target, around target - (-sin, cos).
      const double back = tf - t;  // Arc angle still to go.
      const double th = target_[2] - back;
      const double cx = target_[0] - std::sin(target_[2]);
      const double cy = target_[1] + std::cos(target_[2]);
      x[0] = cx + std::sin(th);
      x[1] = cy - std::cos(th);
      x[2] = th;
      u[0] = 1;
    }
    return true;
  }

 private:
  bool uturn_;
  double arc_, straight_;
  double target_[3];
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_DUBINS_CAR_H_
