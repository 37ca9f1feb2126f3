// Observed order of convergence under mesh refinement: one problem, one
// method, a list of N; the error of the states at the knots against the
// problem's analytic solution, and the least-squares slope of log(error)
// against log(h).
#ifndef TRAJBENCH_HOST_CONVERGENCE_H_
#define TRAJBENCH_HOST_CONVERGENCE_H_

#include <string>
#include <vector>

#include "host/run.h"

namespace trajbench::host {

// max over knots and states of |x_k - x*(t_k)|; NaN without an analytic
// solution.
double KnotStateError(const Problem& problem, const Trajectory& trajectory);

// Least-squares slope of log(errors) against log(1 / intervals): the
// observed order p in error ~ C h^p. Needs two or more positive errors.
double ObservedOrder(const std::vector<int>& intervals,
                     const std::vector<double>& errors);

struct ConvergenceStudy {
  std::vector<int> intervals;
  std::vector<double> errors;  // KnotStateError per N.
  std::vector<RunResult> runs;
  double order = 0.0;                // Over all N.
  std::vector<double> local_orders;  // Between consecutive N.
};

// Runs `spec` at each N (spec.intervals is ignored).
ConvergenceStudy RunConvergence(const Registry& registry, const RunSpec& spec,
                                const std::vector<int>& intervals);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_CONVERGENCE_H_
