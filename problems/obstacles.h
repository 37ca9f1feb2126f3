// Obstacles for the problems whose point is the initial guess (car-maze,
// point-mass-forest, arm-obstacle): discs in the plane, written as path
// constraints in smooth signed-distance form,
//
//   c(p) = r + margin - sqrt(|p - o|^2 + eps^2) <= 0,   eps = 1e-6 m,
//
// i.e. minus the distance from p to the disc's boundary, plus a safety
// margin (a parameter of each problem, default 0.1 m: collocation imposes
// the constraints at its points only and cuts corners between them; the
// harness judges collisions against the true discs), smoothed at the centre
// only (where it is deep inside anyway); the smoothing shifts the boundary
// by at most eps^2 / (2 r). The same constraints form the
// obstacles of the problems' planning views (trajbench::PlanningView), so
// the planners and the harness's clearance figure see one geometry.
#ifndef TRAJBENCH_PROBLEMS_OBSTACLES_H_
#define TRAJBENCH_PROBLEMS_OBSTACLES_H_

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "trajbench/options.h"

namespace trajbench::problems {

struct Disc {
  double x, y, r;
};

// c = r + margin - |p - o| (smoothed): the margin is PlanningView::margin.
template <class S>
S DiscConstraint(const S& px, const S& py, const Disc& d, double margin) {
  using std::sqrt;
  const S dx = px - d.x, dy = py - d.y;
  return d.r + margin - sqrt(dx * dx + dy * dy + 1e-12);
}

// The `margin` parameter every obstacle problem has.
inline OptionSpec MarginOption(const char* default_value) {
  return {.name = "margin",
          .type = OptionType::kDouble,
          .default_value = default_value,
          .description =
              "clearance the obstacle constraints add to the true geometry, m "
              "(PlanningView::margin)",
          .minimum = 0};
}

// "(x, y, r), ..." with three decimals: the layout as problems print it.
inline std::string DescribeDiscs(const std::vector<Disc>& discs) {
  std::string s;
  for (const Disc& d : discs) {
    if (!s.empty()) s += ", ";
    char buf[64];
    std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", d.x, d.y, d.r);
    s += buf;
  }
  return s;
}

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_OBSTACLES_H_
