// Solver plugins: NLP -> point, status and per-iteration history. The host,
// not the plugin, times the call, checks capabilities and records options.
#ifndef TRAJBENCH_SOLVER_H_
#define TRAJBENCH_SOLVER_H_

#include <string>
#include <utility>
#include <vector>

#include "trajbench/kkt.h"
#include "trajbench/nlp.h"
#include "trajbench/status.h"

namespace trajbench {

// The one tolerance spec of a run, mapped by each solver onto its own
// options so that "solved" means the same thing across solvers.
struct SolveSettings {
  double optimality_tolerance = 1e-8;   // Scaled KKT / dual infeasibility.
  double feasibility_tolerance = 1e-9;  // Max constraint violation.
  int max_iterations = 3000;
  double max_wall_time = 0.0;  // Seconds; 0 = no solver-side limit.
};

struct IterationRecord {
  int iteration = 0;
  double objective = 0.0;
  double primal_infeasibility = 0.0;
  double dual_infeasibility = 0.0;
  double mu = 0.0;  // Barrier parameter, or 0.
  double primal_step = 0.0;
  double dual_step = 0.0;
  // What was added to the Hessian's diagonal (inertia correction's delta,
  // a DDP's mu), or 0.
  double regularization = 0.0;
};

struct SolveResult {
  SolveStatus status = SolveStatus::kError;
  int native_code = 0;
  std::string native_message;
  std::vector<double> z;  // Final point, n entries (empty if none).
  // The multipliers at z in kkt.h's convention, if the solver has them
  // (empty otherwise: the host then estimates least-squares multipliers).
  // The host computes the KKT residuals itself either way.
  Multipliers multipliers;
  double objective = 0.0;  // As the solver reports it.
  int iterations = 0;
  std::vector<IterationRecord> history;
  // Every option the solver ran with, its own defaults included where the
  // plugin sets them, as (key, value).
  std::vector<std::pair<std::string, std::string>> settings;
};

class Solver {
 public:
  virtual ~Solver() = default;
  // Solves from nlp.InitialPoint(). Always fills *result; a solve that fails
  // is a result (status), not an error.
  virtual void Solve(Nlp& nlp, const SolveSettings& settings,
                     SolveResult* result) noexcept = 0;
};

// What solver authors derive from: DoSolve may throw; an exception becomes
// status kError with its message.
class SolverBase : public Solver {
 public:
  void Solve(Nlp& nlp, const SolveSettings& settings,
             SolveResult* result) noexcept final {
    try {
      DoSolve(nlp, settings, result);
    } catch (const std::exception& e) {
      result->status = SolveStatus::kError;
      result->native_message = e.what();
    } catch (...) {
      result->status = SolveStatus::kError;
      result->native_message = "unknown exception";
    }
  }

 protected:
  virtual void DoSolve(Nlp& nlp, const SolveSettings& settings,
                       SolveResult* result) = 0;
};

}  // namespace trajbench

#endif  // TRAJBENCH_SOLVER_H_
