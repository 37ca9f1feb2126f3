// The one definition of what a run achieved, which the runner records and
// every table, plot, baseline and comparison reads (the `verdict` and
// `success` columns). Nothing else decides success.
#ifndef TRAJBENCH_HOST_VERDICT_H_
#define TRAJBENCH_HOST_VERDICT_H_

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>

#include "host/record.h"

namespace trajbench::host {

enum class Verdict {
  // Status solved or acceptable, feasible as the harness measures it, and
  // certified (the KKT residuals at the returned point within tolerance),
  // and within the suite's gap tolerance of the reference where both exist.
  kSuccess,
  // A success but for the objective: certified, feasible, and further than
  // `tolerances.gap` from the problem's reference. Counted apart from the
  // failures (a local minimum is a real answer, not the best one).
  kLocalOptimum,
  // Solved or acceptable and feasible, but the KKT residuals at the point
  // exceed the tolerance: not shown to be a minimizer.
  kUncertified,
  // Solved or acceptable, but the trajectory is infeasible (Metrics).
  kInfeasible,
  // Any other status: the solver or the run failed.
  kFailed,
  // The cell could not run (capabilities).
  kSkipped,
};

std::string_view VerdictName(Verdict v);

// A run is certified when the KKT residuals at its point (kkt.h, computed by
// the host) are within the run's solve tolerances times this slack:
//   primal <= slack * feasibility_tolerance,
//   stationarity, complementarity <= slack * optimality_tolerance.
// The slack covers what separates a solver's own stopping test from the
// host's: the solver's internal scaling of the NLP (Ipopt's gradient-based
// scaling), its acceptable level (Ipopt's acceptable_tol is 100 times tol),
// and the rounding of the multipliers. A point that merely satisfies the
// constraints has stationarity of the order of the objective's gradient.
inline constexpr double kCertificateSlack = 1e3;

struct VerdictInputs {
  std::string_view status;  // SolveStatusName, or the runner's own status.
  bool feasible = false;    // Metrics::feasible.
  // Certificate::certified; nullopt when no certificate was computed (a
  // failed run), which never certifies.
  std::optional<bool> certified;
  double objective_gap = NAN;  // Metrics::objective_gap (NaN: no reference).
  double gap_tolerance = NAN;  // tolerances.gap (NaN: not set).
};

Verdict JudgeRun(const VerdictInputs& in);

// Completes a record's verdict and success: keeps the verdict the worker
// judged, and judges a record the runner made itself (timeout, crash, skip)
// from its status alone.
void CompleteVerdict(RunRecord* record);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_VERDICT_H_
