// One run: one cell of the matrix (problem, transcription, solver, grid,
// initializer), executed in this process. Load, set up, initialize,
// transcribe, solve, and measure, with the harness's own metrics.
#ifndef TRAJBENCH_HOST_RUN_H_
#define TRAJBENCH_HOST_RUN_H_

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "host/loader.h"
#include "host/metrics.h"
#include "host/record.h"
#include "host/refine.h"
#include "host/verdict.h"
#include "trajbench/initializer.h"
#include "trajbench/kkt.h"
#include "trajbench/solver.h"
#include "trajbench/trajectory.h"
#include "trajbench/transcription.h"

namespace trajbench::host {

// One plugin of a run: its name, a label for tables, and its options.
struct PluginChoice {
  std::string name;
  std::string label;   // A suite's; empty from `solve`.
  OptionList options;  // The plugin's own keys (no "plugin." prefix).
};

// The one request of a run: the suite's cells (Cell::ToRunSpec) and the
// command's `solve` build it; typed throughout, options included.
struct RunSpec {
  PluginChoice problem;  // options: the problem's parameters.
  PluginChoice transcription;
  PluginChoice solver;
  PluginChoice initializer = {"linear", "", {}};
  int intervals = 0;  // 0: the problem's default.
  // Explicit normalized knots tau_0 = 0 < ... < tau_N = 1; when given they
  // are the grid (and N = knots.size() - 1), otherwise the grid is uniform.
  std::vector<double> knots;
  SolveSettings settings;
  MetricOptions metric_options;
  // tolerances.gap: a certified run further than this (relative) from the
  // problem's reference is a local optimum. NaN: not judged.
  double gap_tolerance = NAN;
  // When the initializer fails: false (default) ends the run with status
  // error; true solves from the problem's default guess instead, and the
  // run records init_status "fallback".
  bool init_fallback = false;
  // Mesh refinement (refine.h): solve, measure each interval's error, change
  // the grid and solve again from the previous solution, until the
  // tolerance, max_passes or max_intervals. None when empty.
  std::optional<RefineSettings> refine;
};

// What the refinement of a run did (RunSpec::refine).
struct RefineOutcome {
  // Every interval's mesh error at or below the tolerance, and no
  // interval's bounds or path constraints violated between the points
  // beyond the feasibility tolerance (MetricOptions), at the last pass.
  bool converged = false;
  // Why it stopped: "tolerance", "violation_between" (the mesh error met
  // its tolerance, but the violation between the points did not halve in a
  // pass), "max_passes", "max_intervals",
  // "not_collocation" (the method has no constraint times, so no mesh
  // error), "no_mesh_error" (the metrics could not be computed), "error" (a
  // solved pass without a trajectory: RunResult::error), or the status of
  // the pass that did not solve.
  std::string stop;
  // One object per pass: pass, intervals, knots, degrees (where the
  // transcription takes one per interval), variables, status, objective,
  // mesh_error, violation (the largest between the points), iterations,
  // time (its setup, initializer and solve, seconds).
  nlohmann::json passes = nlohmann::json::array();
  double time = 0;  // Seconds: every pass's setup, initializer and solve.
};

struct Timing {
  double setup = 0;  // Creating the plugins and transcribing, seconds.
  double init = 0;   // The initializer.
  double solve = 0;  // Wall time of the solver's Solve call.
  // CPU time (user + system, every thread of the process) of the same call.
  double solve_cpu = 0;
  double callback = 0;  // Inside NLP evaluations during the solve.
  double solver = 0;    // solve - callback: the solver's own time.
};

struct EvalCounts {
  long f = 0, grad_f = 0, g = 0, jac = 0, hess = 0, dynamics = 0;
};

struct RunResult {
  RunSpec spec;
  int intervals = 0;
  SolveStatus status = SolveStatus::kError;
  int native_code = 0;
  std::string native_message;
  // Set when the solver says solved or acceptable but the harness measures
  // infeasibility: a warning, shown beside the status.
  std::string status_flag;
  double objective = NAN;  // f at the returned point, evaluated by the harness.
  Metrics metrics;
  // The grid solved on (normalized knots), its intervals' relative local
  // errors (MeshErrors) and their maximum; empty and NaN for methods without
  // constraint times (the shooting methods) or when the metrics failed.
  std::vector<double> tau;
  std::vector<double> mesh_errors;
  double mesh_error = NAN;
  // The same grid's intervals' violation of the bounds and path
  // constraints between the method's points (MeshViolations).
  std::vector<double> mesh_violations;
  // Whether the NLP started from multipliers (a refinement's later pass
  // whose transcription maps them, Nlp::InitialMultipliers).
  bool warm_multipliers = false;
  // Set when the request asked for refinement; the rest of the result is
  // the last pass's, the initial guess's fields the first pass's.
  std::optional<RefineOutcome> refine;
  // The KKT residuals at the returned point, by the host (kkt.h), and
  // whether they are within tolerance (kCertificateSlack).
  KktResiduals kkt;
  bool certified = false;
  // The one verdict (verdict.h).
  Verdict verdict = Verdict::kFailed;
  // The problem's reference: objective, kind, source, tolerance; null if it
  // has none.
  nlohmann::json reference;
  int iterations = 0;
  Timing timing;
  EvalCounts evaluations;
  NlpDims nlp_dims;
  std::vector<IterationRecord> history;
  // Resolved options per plugin role, defaults included.
  std::map<std::string, std::map<std::string, std::string>> options;
  std::vector<std::pair<std::string, std::string>> solver_settings;
  nlohmann::json plugins;  // kind, name, version, backend, path of each.
  // The BLAS and LAPACK libraries loaded and the thread settings
  // (host::LinearAlgebra()), and the 1-minute load average when the run
  // started.
  nlohmann::json linear_algebra;
  double load_average = NAN;
  Trajectory trajectory;  // The solution, with its interpolant.
  // The problem's names of its states and controls, for the trajectory's
  // readers (plots, solve --json --trajectory).
  std::vector<std::string> state_names, control_names;
  // The problem's state and control bounds (nx and nu each, infinite where
  // unbounded), and its analytic optimum at DenseTimes(trajectory) (row-major
  // per time; empty where the problem has none), for the trajectory's
  // readers.
  std::vector<double> x_lower, x_upper, u_lower, u_upper;
  std::vector<double> analytic_x, analytic_u;
  // The initial guess: "ok", "failed" (the run ends) or "fallback" (it went
  // on from the problem's default guess); the initializer's reason; what the
  // initializer reported; and the harness's own metrics of the guess it
  // solved from (the same figures as for the solution).
  std::string init_status;
  std::string init_error;
  InitializerReport init_report;
  Metrics guess_metrics;
  std::string error;  // Why the run could not complete, if it could not.
};

// Why this transcription and solver cannot run this problem (free final
// time, path constraints, fixed initial state, exact Hessian) or, with
// `refine` (nullptr: none), this refinement (ph needs a transcription with
// per-interval degrees, option `degrees`, whose declared range of `degree`
// holds min_degree to max_degree), or empty if they can. The suite runner
// asks it to skip cells before it starts a worker; RunOne asks it too.
std::string CapabilityGap(const ProblemInfo& info,
                          const PluginRecord& transcription,
                          const PluginRecord& solver,
                          const RefineSettings* refine);

// An option given as plugin.key=value (--option): throws UsageError for
// any other form.
struct PluginOption {
  std::string plugin, key, value;
};
PluginOption ParsePluginOption(const std::string& text);
// The grid of a request: its knots if it has any, else `intervals` uniform
// intervals, or the problem's default_intervals when `intervals` is 0. The
// one place that decides the default (RunOne, and the suite's cells).
Grid ResolveGrid(int intervals, const std::vector<double>& knots,
                 const ProblemInfo& info);

// Adds a plugin.key=value option to every plugin of the request with that
// name (set the names first). Throws UsageError if it is malformed or names
// none of them.
void AddOption(const std::string& text, RunSpec* spec);

// Runs one cell. Throws UsageError for bad requests (unknown plugin, option,
// value, grid). Everything that happens after the request is valid is a
// result: a failing solver, NaN from the dynamics, a plugin factory that
// throws all come back as a status with a message.
RunResult RunOne(const Registry& registry, const RunSpec& spec);

// The request's fields of the run record (FieldOrigin::kSpec).
void SetSpecFields(const RunSpec& spec, RunRecord* record);
// The run record of a result: its request's fields and its own
// (FieldOrigin::kRun), with the iteration history, and the trajectory
// (TrajectoryJson) if asked.
RunRecord MakeRecord(const RunResult& result, bool with_trajectory = false);

// `solve --json` and the worker's answer: RecordToJson of the record's spec
// and run fields, the trajectory if asked for and present, and the
// provenance.
nlohmann::json ToJson(const RunResult& result, bool with_trajectory);

// The times at which a trajectory's interpolant is sampled for its readers:
// kDenseSamples per interval (fewer on grids of more than kDensePoints /
// kDenseSamples intervals, never fewer than the knots), knots included.
// Empty when the trajectory does not validate.
inline constexpr int kDenseSamples = 8;
inline constexpr int kDensePoints = 2000;
std::vector<double> DenseTimes(const Trajectory& trajectory);

// The solution's knots: {nx, nu, t, x, u, state_names, control_names}, x
// and u row-major per knot; its interpolant at DenseTimes, dense_t,
// dense_x, dense_u (the same layout); the analytic optimum there,
// analytic_x and analytic_u, where the problem has one; and the bounds
// {x_lower, x_upper, u_lower, u_upper} (null where unbounded). Null if the
// run has no trajectory. What reports and plots draw, so that the
// interpolant's overshoot between the knots is visible.
nlohmann::json TrajectoryJson(const RunResult& result);
// A readable block of the same.
std::string ToText(const RunResult& result);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_RUN_H_
