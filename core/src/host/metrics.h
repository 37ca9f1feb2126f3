// What the harness measures on a returned trajectory (design.md section 5).
// The same code for every method: it reads only the problem and the
// trajectory with its interpolant, never what a solver or transcription
// says about itself.
#ifndef TRAJBENCH_HOST_METRICS_H_
#define TRAJBENCH_HOST_METRICS_H_

#include <cmath>
#include <string>

#include "trajbench/problem.h"
#include "trajbench/trajectory.h"

namespace trajbench::host {

struct MetricOptions {
  // Dense grid: this many equally spaced points per interval (an even number
  // includes the midpoint), plus every knot and every constraint time.
  int dense_points_per_interval = 20;
  // Quadrature for objective_true and collocation_error: 7-point
  // Gauss-Legendre on this many equal sub-intervals of every interval.
  int quadrature_subintervals = 4;
  // Absolute and relative tolerance of the re-simulation (Dormand-Prince).
  double resim_tolerance = 1e-10;
  // Right-hand-side evaluations after which the re-simulation gives up.
  long resim_max_evaluations = 5'000'000;
  // Bound, path, boundary and defect violations at or below this count as
  // feasible.
  double feasibility_tolerance = 1e-6;
};

// NaN marks a figure that does not apply (no reference, no analytic
// solution) or could not be computed (see `error`).
struct Metrics {
  double objective_true = NAN;  // int L dt + Phi on the interpolant.
  double objective_gap = NAN;   // (objective_true - J_ref) / max(1, |J_ref|).
  // max ||x'(t) - f(t, x(t), u(t))||_inf over the constraint times.
  double defect_max = NAN;
  // The same over the dense grid.
  double dense_defect_max = NAN;
  // max over intervals of int |x' - f| dt summed over states (OptimTraj).
  double collocation_error = NAN;
  // max over knots of ||x_sim(t_k) - x(t_k)||_inf, x_sim from x(t_0) under
  // the open-loop u(t).
  double resim_error = NAN;
  // Violation of the final conditions by x_sim(t_f), inf-norm.
  double resim_final_error = NAN;
  double bound_violation = NAN;  // State and control bounds, dense grid.
  // max(c, 0), dense grid; obstacle constraints (PlanningView::obstacles)
  // without their margin, i.e. against the true geometry.
  double path_violation = NAN;
  // Smallest signed distance to the true obstacles of the problem's planning
  // view on the dense grid (negative: inside one); NaN without obstacles.
  double clearance_min = NAN;
  double boundary_violation = NAN;  // Initial and final conditions.
  double state_error = NAN;         // max ||x - x*||_inf, dense grid.
  double control_error = NAN;       // max ||u - u*||_inf, dense grid.
  bool feasible = false;
  std::string error;  // Why a figure could not be computed, if one could not.
};

Metrics ComputeMetrics(const Problem& problem, const Trajectory& trajectory,
                       const MetricOptions& options = {});

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_METRICS_H_
