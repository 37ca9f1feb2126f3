// Conformance checks of plugins through the SDK's contract alone: what the
// test suite runs on every plugin of the build, and `trajbench check
// LIBRARY.so` on any library, an out-of-tree plugin built against the
// installed SDK among them. One definition of each check serves both.
//
// Solvers: seven small NLPs with known answers (SolverCheckNames), each
// solved with SolverCheckSettings():
//   rosenbrock, equality_qp, disk, hs071  solved: |z - x*|_inf and
//       |f - f*| / (1 + |f*|) within the case's tolerances; acceptable: the
//       point feasible to 1e-6 and f not below the optimum; any other
//       status fails;
//   infeasible   never solved or acceptable, and not an error;
//   eval_error   an evaluation error outside the domain: solved near x*,
//                or an honest kEvalError;
//   fatal        a fatal evaluation: kError with the NLP's message.
// A solver that returns kSkipped (its own limits) is a skip, not a failure;
// every case requires the solver to record its settings.
//
// Transcriptions: on built-in problems, each on a 6-interval stretched
// grid from the problem's default guess: the NLP's structure is fixed and
// well formed (CheckNlpStructure), its derivatives match central
// differences (trajbench/derivative_check.h) at the initial point and at
// two points about it, and its trajectory has the grid's knots. A problem
// the transcription's capability bits exclude is a skip.
//
// Problems: the model's derivatives against central differences at
// kProblemCheckPoints random points (DrawProblemCheckPoint, seed 42).
//
// Not thread-safe (plugins and NLPs are not).
#ifndef TRAJBENCH_HOST_CONFORMANCE_H_
#define TRAJBENCH_HOST_CONFORMANCE_H_

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "host/loader.h"
#include "trajbench/nlp.h"
#include "trajbench/problem.h"
#include "trajbench/solver.h"

namespace trajbench::host {

enum class CheckOutcome { kPass, kFail, kSkip };
std::string_view CheckOutcomeName(CheckOutcome outcome);  // ok, FAIL, skip

struct CheckResult {
  std::string check;  // E.g. "rosenbrock", "cartpole: derivatives".
  CheckOutcome outcome = CheckOutcome::kFail;
  std::string detail;  // What was measured, or why it failed or was skipped.
};

// Every plugin: it declares only its kind's capability bits (plugin_meta.h),
// and max_variables with kNeedsDenseDerivatives.
CheckResult CheckCapabilities(const PluginRecord& plugin);

// The solver cases, in order, and the settings they are solved with:
// SolveSettings' tolerances, 100000 iterations (steepest descent needs
// thousands on Rosenbrock's valley) and a 5 s wall-time limit.
const std::vector<std::string>& SolverCheckNames();
SolveSettings SolverCheckSettings();
// The NLP of a solver case (nullptr for an unknown name).
std::unique_ptr<Nlp> MakeSolverCheckNlp(const std::string& name);
// Solves case `name` with a new instance of `solver` and judges it.
CheckResult CheckSolverCase(const PluginRecord& solver,
                            const OptionList& options, const std::string& name);

// What is wrong with the NLP's structure at the evaluable point z (n
// entries), or empty: every Jacobian and Hessian entry in range (the
// Hessian's in the lower triangle) and written finite by an evaluation,
// the structure the same before and after evaluations, every bound pair
// ordered, and a declared stage view true to both structures
// (CheckStageView).
std::string CheckNlpStructure(TranscribedNlp& nlp,
                              const std::vector<double>& z);

// The transcription checks on each problem of `problems` (registry: where
// the problems are found), with the transcription's `options`.
std::vector<CheckResult> CheckTranscription(
    const PluginRecord& transcription, const OptionList& options,
    const Registry& registry, const std::vector<std::string>& problems);
// The built-in problems that CheckTranscription uses by default: fixed and
// free final time, bounds and path constraints, nonlinear dynamics.
const std::vector<std::string>& TranscriptionCheckProblems();

// A point of the problem check: t uniform over the horizon (t_f: the fixed
// one, or a free one's guess); states drawn uniformly in [-2, 2] and
// controls in [-6, 6], each reflected into its bounds (a problem need not
// be finite outside them: the Goddard rocket's drag exp(-500 (h - 1))
// overflows below h = 1 - 1.4); weights mu, nu and w uniform in [-2, 2].
struct ProblemCheckPoint {
  double t = 0;
  std::vector<double> x, u, mu, nu;
  double w = 0;
};
ProblemCheckPoint DrawProblemCheckPoint(const ProblemInfo& info,
                                        std::mt19937& rng);
inline constexpr int kProblemCheckPoints = 25;

std::vector<CheckResult> CheckProblem(const PluginRecord& problem,
                                      const OptionList& options);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_CONFORMANCE_H_
