// arm-obstacle: a planar two-link arm reaching around a disc in its
// workspace; problems/README.md, entry B (obstacle problems).
//
//   x = (q_1, q_2, w_1, w_2): shoulder angle (from the x axis), elbow angle
//   (relative to link 1), and their rates; u = (alpha_1, alpha_2), the joint
//   accelerations (a joint-space double integrator), link lengths 1 m,
//   end effector e(q) = (cos q_1 + cos(q_1 + q_2), sin q_1 + sin(q_1 + q_2)),
//   from e = (1.5, -0.8) to e = (1.5, 0.8), at rest at both ends, T = 2 s,
//   J = int_0^T |u|^2 dt,
//   with a disc of radius 0.3 m at (1.6, 0) that both links must clear.
// The end poses are the elbow-down inverse kinematics (q_2 > 0: the elbow
// lies below the line from the shoulder to the end effector):
//   q_2 = acos((|e|^2 - 2) / 2), q_1 = atan2(e_y, e_x) - atan2(sin q_2,
//   1 + cos q_2).
// The straight line in joint space keeps q_2 = 1.11 and sweeps the end
// effector along the circle |e| = 1.7 through (1.7, 0), inside the disc: it
// is blocked.
// Clearance of the links, in a smooth form: each link carries K = 5 points
// at fractions k / K of its length (CHOMP's body spheres, Zucker et al.
// 2013), each with a signed-distance constraint to the disc inflated to
// R = sqrt(r^2 + (L/(2K))^2) = 0.3162 m. A chord of length L/K whose ends
// lie outside the inflated disc stays at least sqrt(R^2 - (L/(2K))^2) = r
// from its centre, so the constraints guarantee that the whole links clear
// the disc itself. The planning space is joint space (q_1, q_2).
// Reference: none; the problem's point is the initial guess.
#ifndef TRAJBENCH_PROBLEMS_ARM_OBSTACLE_H_
#define TRAJBENCH_PROBLEMS_ARM_OBSTACLE_H_

#include <cmath>

#include "obstacles.h"
#include "trajbench/problem_model.h"

namespace trajbench::problems {

class ArmObstacle {
 public:
  static constexpr int kStates = 4;
  static constexpr int kControls = 2;
  static constexpr int kPointsPerLink = 5;
  static constexpr int kPath = 2 * kPointsPerLink;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "arm-obstacle";
    m.version = "1.0";
    m.description = "planar two-link arm reaching around a disc, min int |u|^2";
    m.options = {{.name = "duration",
                  .type = OptionType::kDouble,
                  .default_value = "2",
                  .description = "T, s",
                  .minimum = 0,
                  .minimum_open = true},
                 MarginOption("0.05")};
    return m;
  }

  explicit ArmObstacle(const Options& p)
      : T_(p.GetDouble("duration")), margin_(p.GetDouble("margin")) {
    const double half = 1.0 / (2 * kPointsPerLink);
    inflated_ = {1.6, 0.0, std::sqrt(0.3 * 0.3 + half * half)};
    Ik(1.5, -0.8, &q0_[0], &q0_[1]);
    Ik(1.5, 0.8, &qf_[0], &qf_[1]);
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description +
                       "; disc (1.6, 0) r = 0.3 m (constraints: 5 points per "
                       "link, disc inflated to r = 0.3162)";
    info.state_names = {"q1", "q2", "w1", "w2"};
    info.state_units = {"rad", "rad", "rad/s", "rad/s"};
    info.control_names = {"alpha1", "alpha2"};
    info.control_units = {"rad/s^2", "rad/s^2"};
    info.num_path = kPath;
    info.final_time = T_;
    info.x_lower.assign(4, -kInfinity);
    info.x_upper.assign(4, kInfinity);
    info.u_lower.assign(2, -kInfinity);
    info.u_upper.assign(2, kInfinity);
    info.x0_lower = info.x0_upper = {q0_[0], q0_[1], 0, 0};
    info.xf_lower = info.xf_upper = {qf_[0], qf_[1], 0, 0};
    info.default_intervals = 50;
    PlanningView& v = info.planning;
    v.config = {0, 1};
    v.config_rate = {2, 3};
    v.state_lower = {-M_PI, -M_PI, -8, -8};
    v.state_upper = {M_PI, M_PI, 8, 8};
    v.control_lower = {-20, -20};
    v.control_upper = {20, 20};
    for (int j = 0; j < kPath; ++j) v.obstacles.push_back(j);
    v.goal_index = {0, 1, 2, 3};
    v.goal = {qf_[0], qf_[1], 0, 0};
    v.margin = margin_;
    v.goal_tolerance = 0.3;
    return info;
  }

  template <class S>
  Vec<S, 4> Dynamics(const S&, const Vec<S, 4>& x, const Vec<S, 2>& u) const {
    return Vec<S, 4>(x(2), x(3), u(0), u(1));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 4>&, const Vec<S, 2>& u) const {
    return u(0) * u(0) + u(1) * u(1);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 4>&) const {
    return S(0.0);
  }
  template <class S>
  Vec<S, kPath> PathConstraints(const S&, const Vec<S, 4>& x,
                                const Vec<S, 2>&) const {
    using std::cos;
    using std::sin;
    const S c1 = cos(x(0)), s1 = sin(x(0));
    const S c12 = cos(x(0) + x(1)), s12 = sin(x(0) + x(1));
    Vec<S, kPath> c;
    for (int k = 1; k <= kPointsPerLink; ++k) {
      const double f = static_cast<double>(k) / kPointsPerLink;
      c(k - 1) = DiscConstraint(S(f * c1), S(f * s1), inflated_, margin_);
      c(kPointsPerLink + k - 1) =
          DiscConstraint(S(c1 + f * c12), S(s1 + f * s12), inflated_, margin_);
    }
    return c;
  }

 private:
  static void Ik(double ex, double ey, double* q1, double* q2) {
    *q2 = std::acos((ex * ex + ey * ey - 2.0) / 2.0);
    *q1 = std::atan2(ey, ex) - std::atan2(std::sin(*q2), 1.0 + std::cos(*q2));
  }

  double T_;
  double margin_;
  Disc inflated_;
  double q0_[2], qf_[2];
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_ARM_OBSTACLE_H_
