// Status codes shared by every component of trajbench.
//
// EvalStatus is what one evaluation (of a problem function or of an NLP
// function) returns across the plugin boundary instead of throwing.
// SolveStatus is the one status enum of all solvers (results/SCHEMA.md,
// status); each solver plugin maps its native codes onto it and keeps the
// native code and message beside it.
#ifndef TRAJBENCH_STATUS_H_
#define TRAJBENCH_STATUS_H_

#include <limits>
#include <optional>
#include <string_view>

namespace trajbench {

// An infinite bound: a free component or an absent constraint side.
inline constexpr double kInfinity = std::numeric_limits<double>::infinity();

enum class EvalStatus : int {
  kOk = 0,
  // The function is not defined at this point: NaN or Inf in the result, a
  // failed inner Newton solve, a singularity. Recoverable: a solver may cut
  // its step and try again.
  kEvalError = 1,
  // A programming or configuration error (an exception inside a plugin).
  // Not recoverable.
  kFatal = 2,
};

enum class SolveStatus : int {
  kSolved = 0,          // Converged to the requested tolerances.
  kAcceptable = 1,      // Converged only to the solver's looser tolerances.
  kInfeasible = 2,      // The solver proved or detected local infeasibility.
  kIterationLimit = 3,  // Stopped at its iteration limit.
  kTimeLimit = 4,       // Stopped at its own time limit.
  kDiverged = 5,        // Iterates diverged, or the search direction failed.
  kEvalError = 6,     // An evaluation failed and the solver could not recover.
  kSkipped = 7,       // The cell was not run (unsupported capability).
  kCrashed = 8,       // The run's process died (signal).
  kTimeout = 9,       // The harness killed the run at its wall-time limit.
  kOutOfMemory = 10,  // The run exceeded its memory limit.
  kError = 11,        // Anything else: bad configuration, internal error.
};

// Stable lower-case names, used as the `status` value in every output.
std::string_view SolveStatusName(SolveStatus status);
std::optional<SolveStatus> SolveStatusFromName(std::string_view name);

}  // namespace trajbench

#endif  // TRAJBENCH_STATUS_H_
