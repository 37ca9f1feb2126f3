// point-mass-forest: a double integrator in the plane among discs;
// problems/README.md, entry B (obstacle problems).
//
//   x = (p_x, p_y, v_x, v_y), u = (a_x, a_y), |a_i| <= 2 m/s^2,
//   p' = v, v' = a, from (0, 0) at rest to (10, 10) at rest, T = 10 s,
//   J = int_0^T |a|^2 dt,
//   among 25 discs of radius 0.4 to 0.9 m, as path constraints
//   r_j - |p - o_j| <= 0 (obstacles.h).
// The layout is part of the problem: the parameter `layout_seed` (default 1)
// draws it with SplitMix64 (Steele, Lea and Flood 2014; portable, unlike
// the distributions of <random>), rejecting discs that touch the start, the
// goal or another disc (gaps of at least 0.3 m, so passages exist). The
// first disc is always the one of radius 0.9 at (5, 5), which blocks the
// straight line. The description prints the layout. Parameters goal_x and
// goal_y move the goal (the layout stays), e.g. into a disc for tests of an
// unsolvable planning query.
// Reference: none; the problem's point is the initial guess (the
// initial-guess study, README).
#ifndef TRAJBENCH_PROBLEMS_POINT_MASS_FOREST_H_
#define TRAJBENCH_PROBLEMS_POINT_MASS_FOREST_H_

#include <cstdint>
#include <vector>

#include "obstacles.h"
#include "trajbench/problem_model.h"

namespace trajbench::problems {

class PointMassForest {
 public:
  static constexpr int kStates = 4;
  static constexpr int kControls = 2;
  static constexpr int kPath = 25;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "point-mass-forest";
    m.version = "1.0";
    m.description =
        "double integrator in the plane among 25 discs, min int |a|^2";
    m.options = {
        {"layout_seed", OptionType::kInt, "1", "seed of the disc layout", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "10",
         .description = "T, s",
         .minimum = 0,
         .minimum_open = true},
        MarginOption("0.1"),
        {"goal_x", OptionType::kDouble, "10", "p_x(T), m", {}},
        {"goal_y", OptionType::kDouble, "10", "p_y(T), m", {}},
    };
    return m;
  }

  explicit PointMassForest(const Options& p)
      : T_(p.GetDouble("duration")),
        margin_(p.GetDouble("margin")),
        goal_{p.GetDouble("goal_x"), p.GetDouble("goal_y")},
        discs_(Layout(static_cast<uint64_t>(p.GetInt("layout_seed")))) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description =
        Meta().description + "; discs (x, y, r) [m]: " + DescribeDiscs(discs_);
    info.state_names = {"px", "py", "vx", "vy"};
    info.state_units = {"m", "m", "m/s", "m/s"};
    info.control_names = {"ax", "ay"};
    info.control_units = {"m/s^2", "m/s^2"};
    info.num_path = kPath;
    info.final_time = T_;
    info.x_lower.assign(4, -kInfinity);
    info.x_upper.assign(4, kInfinity);
    info.u_lower = {-2, -2};
    info.u_upper = {2, 2};
    info.x0_lower = info.x0_upper = {0, 0, 0, 0};
    info.xf_lower = info.xf_upper = {goal_[0], goal_[1], 0, 0};
    info.default_intervals = 50;
    PlanningView& v = info.planning;
    v.config = {0, 1};
    v.config_rate = {2, 3};
    v.state_lower = {-1, -1, -4, -4};
    v.state_upper = {11, 11, 4, 4};
    v.control_lower = {-2, -2};
    v.control_upper = {2, 2};
    for (int j = 0; j < kPath; ++j) v.obstacles.push_back(j);
    v.goal_index = {0, 1, 2, 3};
    v.goal = {goal_[0], goal_[1], 0, 0};
    v.margin = margin_;
    v.goal_tolerance = 0.5;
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
    Vec<S, kPath> c;
    for (int j = 0; j < kPath; ++j)
      c(j) = DiscConstraint(x(0), x(1), discs_[j], margin_);
    return c;
  }

  const std::vector<Disc>& discs() const { return discs_; }

 private:
  static std::vector<Disc> Layout(uint64_t seed) {
    uint64_t state = seed;
    auto next = [&state]() {  // SplitMix64, uniform in [0, 1).
      uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
      z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
      z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
      z ^= z >> 31;
      return static_cast<double>(z >> 11) * 0x1.0p-53;
    };
    std::vector<Disc> discs = {{5.0, 5.0, 0.9}};
    auto fits = [&discs](const Disc& d) {
      for (auto [x, y] : {std::pair{0.0, 0.0}, std::pair{10.0, 10.0}}) {
        if (std::hypot(d.x - x, d.y - y) < d.r + 0.8) return false;
      }
      for (const Disc& e : discs) {
        if (std::hypot(d.x - e.x, d.y - e.y) < d.r + e.r + 0.3) return false;
      }
      return true;
    };
    for (int attempt = 0; static_cast<int>(discs.size()) < kPath; ++attempt) {
      if (attempt == 1000000) {
        throw OptionError("point-mass-forest: layout_seed " +
                          std::to_string(seed) + " leaves no room for " +
                          std::to_string(kPath) + " discs");
      }
      Disc d{0.5 + 9.0 * next(), 0.5 + 9.0 * next(), 0.4 + 0.5 * next()};
      if (fits(d)) discs.push_back(d);
    }
    return discs;
  }

  double T_;
  double margin_;
  double goal_[2];
  std::vector<Disc> discs_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_POINT_MASS_FOREST_H_
