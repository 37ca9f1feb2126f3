// car-maze: the kinematic car of A2 through a maze of pillars;
// problems/README.md, entry B (obstacle problems).
//
//   x = (p_x, p_y, theta), u = (v, s), 0 <= v <= 2 m/s, |s| <= 0.6 rad,
//   x' = (v cos theta, v sin theta, (v / L) tan s), L = 1 m,
//   in the square [0, 10]^2, from (1, 1, 0) to (9, 9, pi/2), T = 20 s,
//   J = int_0^T (v^2 + s^2) dt,
//   two walls of pillars of radius 0.5 m spaced 0.9 m apart: along y = 3.5
//   from x = 0 to 7.5 (centres 0, 0.9, ..., 7.2) and along y = 6.5 from
//   x = 2.5 to 10 (centres 2.5, 3.4, ..., 9.7), so that the straight line
//   is blocked twice and the car must snake through the gaps at the right
//   of the first wall and the left of the second.
// The pillars are path constraints in signed-distance form (obstacles.h);
// the car is a point at its rear axle. Reference: none; the problem's point
// is the initial guess (the initial-guess study, README).
#ifndef TRAJBENCH_PROBLEMS_CAR_MAZE_H_
#define TRAJBENCH_PROBLEMS_CAR_MAZE_H_

#include <cmath>
#include <vector>

#include "obstacles.h"
#include "trajbench/problem_model.h"

namespace trajbench::problems {

class CarMaze {
 public:
  static constexpr int kStates = 3;
  static constexpr int kControls = 2;
  static constexpr int kPath = 18;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "car-maze";
    m.version = "1.0";
    m.description =
        "the kinematic car through two walls of pillars, "
        "min int (v^2 + s^2)";
    m.options = {{.name = "duration",
                  .type = OptionType::kDouble,
                  .default_value = "20",
                  .description = "T, s",
                  .minimum = 0,
                  .minimum_open = true},
                 MarginOption("0.1")};
    return m;
  }

  explicit CarMaze(const Options& p)
      : T_(p.GetDouble("duration")), margin_(p.GetDouble("margin")) {
    for (int k = 0; k < 9; ++k) pillars_.push_back({0.9 * k, 3.5, 0.5});
    for (int k = 0; k < 9; ++k) pillars_.push_back({2.5 + 0.9 * k, 6.5, 0.5});
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description +
                       "; pillars (x, y, r) [m]: " + DescribeDiscs(pillars_);
    info.state_names = {"px", "py", "theta"};
    info.state_units = {"m", "m", "rad"};
    info.control_names = {"v", "s"};
    info.control_units = {"m/s", "rad"};
    info.num_path = kPath;
    info.final_time = T_;
    info.x_lower = {0, 0, -kInfinity};
    info.x_upper = {10, 10, kInfinity};
    info.u_lower = {0, -0.6};
    info.u_upper = {2, 0.6};
    info.x0_lower = info.x0_upper = {1, 1, 0};
    info.xf_lower = info.xf_upper = {9, 9, M_PI / 2};
    info.default_intervals = 80;
    PlanningView& v = info.planning;
    v.config = {0, 1};
    v.config_rate = {-1, -1};
    v.heading = 2;
    v.state_lower = {0, 0, -2 * M_PI};
    v.state_upper = {10, 10, 2 * M_PI};
    v.control_lower = {0, -0.6};
    v.control_upper = {2, 0.6};
    for (int j = 0; j < kPath; ++j) v.obstacles.push_back(j);
    v.goal_index = {0, 1, 2};
    v.goal = {9, 9, M_PI / 2};
    v.margin = margin_;
    v.goal_tolerance = 0.5;
    return info;
  }

  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 2>& u) const {
    using std::cos;
    using std::sin;
    using std::tan;
    return Vec<S, 3>(u(0) * cos(x(2)), u(0) * sin(x(2)), u(0) * tan(u(1)));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 2>& u) const {
    return u(0) * u(0) + u(1) * u(1);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 3>&) const {
    return S(0.0);
  }
  template <class S>
  Vec<S, kPath> PathConstraints(const S&, const Vec<S, 3>& x,
                                const Vec<S, 2>&) const {
    Vec<S, kPath> c;
    for (int j = 0; j < kPath; ++j)
      c(j) = DiscConstraint(x(0), x(1), pillars_[j], margin_);
    return c;
  }

 private:
  double T_;
  double margin_;
  std::vector<Disc> pillars_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_CAR_MAZE_H_
