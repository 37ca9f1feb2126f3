// The run record: the one definition of what a run leaves behind. One table
// of fields (name, type, unit, meaning; TRAJBENCH_RUN_FIELDS below) from
// which everything else follows:
//   - the JSON of `solve --json` and of a worker's result (RecordToJson),
//   - the columns of the store's runs table (Store::RecordRun, ReadRuns),
//   - the fields the report and compare read (RunRecord::operator[] takes a
//     Field, so a name that is not in the table does not compile),
//   - the runs table of results/SCHEMA.md (`trajbench schema` prints it;
//     tests/harness_test.sh requires the document to hold it verbatim).
//
// Who sets a field (its origin):
//   spec     the request (RunSpec): the worker, `solve` and the runner;
//   cell     the suite's cell only (labels, seed, limits, key, builds);
//   run      the worker's measurements (RunOne, host::MakeRecord);
//   process  the runner and the store (how the worker ended, when and where
//            the row was written).
// The runner takes the `run` fields from the worker and sets every other one
// itself, so a worker cannot rewrite its own cell.
//
// Not thread-safe; a record is a value.
#ifndef TRAJBENCH_HOST_RECORD_H_
#define TRAJBENCH_HOST_RECORD_H_

#include <initializer_list>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "trajbench/solver.h"

namespace trajbench::host {

enum class FieldType {
  kText,     // UTF-8 text; SQLite TEXT. Null and "" are distinct.
  kInteger,  // 64-bit integer; SQLite INTEGER.
  kBool,     // true or false; SQLite INTEGER 0 or 1.
  kReal,     // double, +-inf allowed; SQLite REAL. NaN is null.
  kJson,     // a JSON value (object or list); SQLite TEXT, compact.
};
std::string_view FieldTypeName(FieldType type);  // text, integer, ...
const char* FieldSqlType(
    FieldType type);  // TEXT, INTEGER, REAL, TEXT JSON, INTEGER BOOLEAN

enum class FieldOrigin { kSpec, kCell, kRun, kProcess };
std::string_view FieldOriginName(FieldOrigin origin);

// X(name, type, origin, unit, meaning). Units: "s" seconds, "-" none
// (text, flags, counts of things), "1" dimensionless, "x" the state's units,
// "x/s" the state's units per second, "J" the objective's units, "MB".
// The order is the column order.
// clang-format off
#define TRAJBENCH_RUN_FIELDS(X)                                                 \
  X(run_key, kText, kCell, "-", "the cell's key (16 hex digits): primary key") \
  X(experiment_id, kInteger, kProcess, "-", "the experiment that recorded the row") \
  X(problem, kText, kSpec, "-", "the problem plugin's name") \
  X(problem_label, kText, kCell, "-", "the problem's label in tables") \
  X(problem_set, kText, kCell, "-", "the problem set the entry came from, or empty") \
  X(problem_params, kJson, kSpec, "-", "the problem's parameters (object)") \
  X(transcription, kText, kSpec, "-", "the transcription plugin's name") \
  X(transcription_label, kText, kCell, "-", "its label in tables") \
  X(transcription_options, kJson, kSpec, "-", "its options as given (object)") \
  X(solver, kText, kSpec, "-", "the solver plugin's name") \
  X(solver_label, kText, kCell, "-", "its label in tables") \
  X(solver_options, kJson, kSpec, "-", "its options as given (object)") \
  X(initializer, kText, kSpec, "-", "the initializer plugin's name") \
  X(initializer_label, kText, kCell, "-", "its label in tables") \
  X(initializer_options, kJson, kSpec, "-", "its options as given (object)") \
  X(method, kText, kCell, "-", "`transcription_label/solver_label/initializer_label`") \
  X(intervals, kInteger, kSpec, "-", "N, the grid's intervals") \
  X(knots, kJson, kSpec, "1", "explicit normalized knots (list from 0 to 1), or null for a uniform grid of `intervals`") \
  X(seed, kInteger, kCell, "-", "the seed of the cell") \
  X(repetition, kInteger, kCell, "-", "the repetition (0-based)") \
  X(optimality_tolerance, kReal, kSpec, "1", "the solve setting every solver maps onto its own (Ipopt's tol)") \
  X(feasibility_tolerance, kReal, kSpec, "1", "the solve setting for the constraint violation") \
  X(max_iterations, kInteger, kSpec, "-", "the solve setting for the solver's iterations") \
  X(solver_time_limit, kReal, kSpec, "s", "`tolerances.solver_time`: the solver's own time limit (CPU time for Ipopt), or 0 for none") \
  X(metric_feasibility_tolerance, kReal, kSpec, "1", "the harness's feasibility threshold (absolute, in each measure's units)") \
  X(time_limit, kReal, kCell, "s", "the worker's wall-time limit, enforced by the runner") \
  X(memory_limit_mb, kReal, kCell, "MB", "the worker's address-space limit (RLIMIT_AS); 0 for none") \
  X(objective_tolerance, kReal, kCell, "1", "relative objective drift the CI baseline accepts") \
  X(continuity_tolerance, kReal, kSpec, "x", "the shooting methods' threshold for `continuity_gap`") \
  X(resimulation_tolerance, kReal, kSpec, "x", "the shooting methods' threshold for `resim_error`") \
  X(gap_tolerance, kReal, kSpec, "1", "`tolerances.gap`: relative gap beyond which a certified run is a local optimum; null if not set") \
  X(certificate_slack, kReal, kRun, "1", "the factor on the solve tolerances within which the KKT residuals certify (kCertificateSlack)") \
  X(status, kText, kRun, "-", "solved, acceptable, infeasible, iteration_limit, time_limit, diverged, eval_error, skipped, crashed, timeout, out_of_memory, error") \
  X(verdict, kText, kRun, "-", "the harness's verdict (see Verdicts): success, local_optimum, uncertified, infeasible, failed, skipped") \
  X(success, kBool, kRun, "-", "verdict = success") \
  X(native_status, kInteger, kRun, "-", "the solver's own return code") \
  X(native_message, kText, kRun, "-", "the solver's own message; for crashed, timeout and out_of_memory the harness's account; for skipped the reason") \
  X(status_flag, kText, kRun, "-", "set when the solver claims success on a trajectory the harness measures infeasible, naming the parts") \
  X(error, kText, kRun, "-", "why the run could not complete") \
  X(metric_error, kText, kRun, "-", "why a metric could not be computed") \
  X(feasible, kBool, kRun, "-", "every part of feasibility holds (see Feasibility)") \
  X(infeasible_parts, kText, kRun, "-", "the parts that fail, comma-separated, in the order of Feasibility; empty when feasible") \
  X(certified, kBool, kRun, "-", "the KKT residuals are within `certificate_slack` times the tolerances; null when none were computed (`kkt_error`)") \
  X(kkt_primal, kReal, kRun, "1", "max violation of the NLP's constraints and variable bounds at the returned point, unscaled") \
  X(kkt_stationarity, kReal, kRun, "1", "inf-norm of the Lagrangian's gradient, multipliers of the wrong sign included, divided by Ipopt's s_d") \
  X(kkt_complementarity, kReal, kRun, "1", "largest multiplier times distance to its bound, divided by Ipopt's s_c") \
  X(kkt_multipliers, kText, kRun, "-", "`solver` or `least_squares`: whose multipliers the residuals use") \
  X(kkt_error, kText, kRun, "-", "why the residuals could not be computed") \
  X(objective, kReal, kRun, "J", "f at the returned point, evaluated by the harness") \
  X(final_time, kReal, kRun, "s", "t_f of the returned trajectory (a free final time's optimum, the fixed one otherwise); null without a trajectory") \
  X(objective_true, kReal, kRun, "J", "the running cost integrated on the trajectory's interpolant (composite 7-point Gauss-Legendre) plus the terminal cost") \
  X(objective_gap, kReal, kRun, "1", "(objective_true - reference_objective) / max(abs(reference_objective), 1e-6), signed; null without a reference") \
  X(defect_max, kReal, kRun, "x/s", "max abs(x' - f(t, x, u)) at the method's constraint times; null for methods without (shooting)") \
  X(dense_defect_max, kReal, kRun, "x/s", "the same on the dense grid (20 points per interval, the knots and the constraint times)") \
  X(collocation_error, kReal, kRun, "x", "max over intervals of the integral of sum abs(x' - f)") \
  X(mesh_error, kReal, kRun, "1", "max over the grid's intervals of the relative local error max_i (integral of abs(x'_i - f_i)) / (1 + w_i), w_i the largest abs(x_i) and abs(x'_i) at the knots (Betts 2010, 4.7.1); null without constraint times") \
  X(resim_error, kReal, kRun, "x", "max over knots of abs(x_sim - x), x_sim integrated from x(t_0) under the open-loop u(t) by Dormand-Prince 5(4) at 1e-10") \
  X(resim_final_error, kReal, kRun, "x", "violation of the final conditions by x_sim(t_f)") \
  X(continuity_gap, kReal, kRun, "x", "max over intervals of abs(x_sim,k(t_{k+1}) - x(t_{k+1})), x_sim,k integrated over that interval alone from x(t_k)") \
  X(bound_violation_points, kReal, kRun, "x", "state and control bound excess at the knots and constraint times (the bound's units)") \
  X(bound_violation, kReal, kRun, "x", "the same on the dense grid") \
  X(path_violation, kReal, kRun, "-", "max path-constraint value above 0 on the dense grid, in the constraint's units; obstacles without their margin") \
  X(clearance_min, kReal, kRun, "x", "smallest signed distance to the obstacles on the dense grid; null without obstacles") \
  X(boundary_violation, kReal, kRun, "x", "initial and final conditions, and a free final time's bounds") \
  X(state_error, kReal, kRun, "x", "max abs error of the states against the analytic solution, where there is one") \
  X(control_error, kReal, kRun, "-", "the same for the controls, in their units") \
  X(reference_objective, kReal, kRun, "J", "the problem's reference objective; null without one") \
  X(reference_kind, kText, kRun, "-", "analytic, verified_source, computed or unverified") \
  X(reference_source, kText, kRun, "-", "where the reference comes from, with the grid or method it belongs to") \
  X(reference_tolerance, kReal, kRun, "1", "the relative tolerance the reference's source supports") \
  X(refine, kJson, kSpec, "-", "the mesh refinement asked for ({strategy, tolerance, max_passes, max_intervals}, with min_degree and max_degree for ph), or null for none") \
  X(init_fallback, kBool, kSpec, "-", "the suite lets a failed initializer fall back to the problem's default guess") \
  X(init_status, kText, kRun, "-", "`ok`, `failed` (the run ends) or `fallback`") \
  X(init_error, kText, kRun, "-", "the initializer's reason when it failed") \
  X(guess_feasible, kBool, kRun, "-", "the harness's `feasible` of the initial guess") \
  X(guess_objective_true, kReal, kRun, "J", "`objective_true` of the initial guess") \
  X(guess_dense_defect_max, kReal, kRun, "x/s", "`dense_defect_max` of the initial guess") \
  X(guess_resim_error, kReal, kRun, "x", "`resim_error` of the initial guess") \
  X(guess_bound_violation, kReal, kRun, "x", "`bound_violation` of the initial guess") \
  X(guess_path_violation, kReal, kRun, "-", "`path_violation` of the initial guess") \
  X(guess_boundary_violation, kReal, kRun, "x", "`boundary_violation` of the initial guess") \
  X(guess_clearance_min, kReal, kRun, "x", "`clearance_min` of the initial guess") \
  X(guess_metric_error, kText, kRun, "-", "why a metric of the guess could not be computed") \
  X(init_report, kJson, kRun, "-", "what the initializer reported of itself: figures and notes (object)") \
  X(iterations, kInteger, kRun, "-", "the solver's iterations") \
  X(setup_time, kReal, kRun, "s", "wall time creating the plugins and transcribing") \
  X(init_time, kReal, kRun, "s", "wall time of the initializer") \
  X(solve_time, kReal, kRun, "s", "wall time of the solver's Solve call") \
  X(solve_cpu_time, kReal, kRun, "s", "CPU time (user + system, every thread) of the same call") \
  X(callback_time, kReal, kRun, "s", "wall time inside NLP evaluations during the solve") \
  X(solver_time, kReal, kRun, "s", "solve_time - callback_time: the solver's own time") \
  X(eval_f, kInteger, kRun, "-", "objective evaluations") \
  X(eval_grad_f, kInteger, kRun, "-", "gradient evaluations") \
  X(eval_g, kInteger, kRun, "-", "constraint evaluations") \
  X(eval_jacobian, kInteger, kRun, "-", "Jacobian evaluations") \
  X(eval_hessian, kInteger, kRun, "-", "Hessian evaluations") \
  X(eval_dynamics, kInteger, kRun, "-", "single-stage dynamics evaluations (Nlp::EvalDynamics)") \
  X(nlp_variables, kInteger, kRun, "-", "n, the NLP's variables") \
  X(nlp_constraints, kInteger, kRun, "-", "m, the NLP's constraints") \
  X(nlp_jacobian_nonzeros, kInteger, kRun, "-", "structural nonzeros of the constraint Jacobian") \
  X(nlp_hessian_nonzeros, kInteger, kRun, "-", "structural nonzeros of the Lagrangian's Hessian (lower triangle)") \
  X(refine_converged, kBool, kRun, "-", "the last pass's mesh_error is at or below the refinement's tolerance and no interval violates the bounds or path constraints between its points; null without refinement") \
  X(refine_stop, kText, kRun, "-", "why refinement stopped: tolerance, violation_between (the mesh error met, the violation between the points not falling by a quarter in a pass), max_passes, max_intervals, not_collocation, no_mesh_error, error (a solved pass without a trajectory), or the status of the pass that did not solve") \
  X(refine_passes, kJson, kRun, "-", "one object per pass (pass, intervals, knots, degrees where the transcription takes them per interval, variables, status, objective, mesh_error, violation (between the points, the largest), iterations, warm_multipliers (whether the pass started from the previous pass's multipliers), time); the run's other fields are the last pass's (list)") \
  X(refine_time, kReal, kRun, "s", "wall time of every pass's setup, initializer and solve") \
  X(resolved_options, kJson, kRun, "-", "every option of every plugin role, defaults included ({role: {key: value}})") \
  X(solver_settings, kJson, kRun, "-", "what the solver ran with, by its own names (object)") \
  X(plugins, kJson, kRun, "-", "the four plugins of the run: kind, name, version, backend version, path, build id, build tag (list)") \
  X(linear_algebra, kJson, kRun, "-", "the BLAS and LAPACK libraries the run had loaded (resolved paths), and its thread variables (object)") \
  X(threads, kInteger, kCell, "-", "BLAS and OpenMP threads of the worker (`limits.threads`)") \
  X(build, kText, kCell, "-", "the builds the cell ran with, part of its key: `name@version#id;` per plugin, then `host#id`") \
  X(load_average, kReal, kRun, "1", "the machine's 1-minute load average when the run started") \
  X(wall_time, kReal, kProcess, "s", "from the worker's start to its end, as the runner saw it") \
  X(cpu_time, kReal, kProcess, "s", "CPU time (user + system) of the whole worker process, from its rusage") \
  X(exit_code, kInteger, kProcess, "-", "the worker's exit code; null if a signal ended it") \
  X(signal, kInteger, kProcess, "-", "the signal that ended the worker; null if none") \
  X(stderr_tail, kText, kProcess, "-", "the last 4000 bytes of the worker's stderr") \
  X(stdout_tail, kText, kProcess, "-", "the same of its stdout (what plugins print; the result has a channel of its own)") \
  X(jobs, kInteger, kProcess, "-", "workers in parallel") \
  X(concurrent, kBool, kProcess, "-", "jobs > 1: timings taken while other workers ran") \
  X(forked_from, kText, kProcess, "-", "`zygote` (the worker forked from the zygote, the run's plugin libraries loaded) or `runner` (forked from the runner, loading its own); null for a cell the runner skipped without a worker") \
  X(host, kText, kProcess, "-", "the machine that wrote the row") \
  X(finished, kText, kProcess, "-", "when the row was written (UTC, ISO 8601)")
// clang-format on

enum class Field : int {
#define TRAJBENCH_FIELD_ENUM(name, type, origin, unit, meaning) name,
  TRAJBENCH_RUN_FIELDS(TRAJBENCH_FIELD_ENUM)
#undef TRAJBENCH_FIELD_ENUM
};

struct FieldSpec {
  Field field;
  const char* name;
  FieldType type;
  FieldOrigin origin;
  const char* unit;
  const char* meaning;
};

// Every field, in column order.
const std::vector<FieldSpec>& RunFields();
const FieldSpec& Spec(Field field);
std::optional<Field> FindField(std::string_view name);

// The runs table of results/SCHEMA.md: one Markdown row per field.
std::string FieldTableMarkdown();

class RunRecord {
 public:
  // Every field null.
  RunRecord();

  // The value: null, or of the field's type (kReal: a double, +-inf
  // included; kBool: a boolean; kJson: any JSON value).
  const nlohmann::json& operator[](Field field) const {
    return values_[static_cast<int>(field)];
  }
  double Real(Field field) const;       // NaN when null.
  std::string Text(Field field) const;  // "" when null.
  bool Flag(Field field) const;         // false when null.

  // Sets a field. Accepts null (and NaN) for every type; for kInteger an
  // integer, for kBool a boolean or 0/1, for kReal a number or "inf"/"-inf",
  // for kText a string, for kJson anything. Throws std::invalid_argument
  // naming the field for any other value.
  void Set(Field field, nlohmann::json value);

  // The solver's per-iteration history, in order.
  std::vector<IterationRecord> history;
  // The solution's knots (TrajectoryJson), or null.
  nlohmann::json trajectory;

 private:
  std::vector<nlohmann::json> values_;
};

// A real as JSON, which has no infinities: the number, "inf" or "-inf",
// and null for NaN. The one spelling of infinities in records, the store's
// reads and the reports.
nlohmann::json RealToJson(double value);
// The inverse: a number as it is, "inf" and "-inf" as infinities, NaN for
// anything else (null included).
double RealFromJson(const nlohmann::json& value);

// The fields of these origins as one flat JSON object, null included;
// kReal infinities are written as "inf" and "-inf".
nlohmann::json FieldsToJson(const RunRecord& record,
                            std::initializer_list<FieldOrigin> origins);
// The same with "history_columns" and "history" (rows of those columns),
// and "trajectory" when the record has one.
nlohmann::json RecordToJson(const RunRecord& record,
                            std::initializer_list<FieldOrigin> origins);
// Reads every field the object has (other keys are ignored), with history
// and trajectory. Throws std::invalid_argument naming the key whose value
// does not fit its field.
RunRecord RecordFromJson(const nlohmann::json& json);

// The columns of the per-iteration history (IterationRecord).
const std::vector<std::string>& HistoryColumns();

// A record the runner makes when the worker gave none (skipped, timeout,
// crashed, ...): the status, and the message as native_message and error.
RunRecord FailureRecord(const std::string& status, const std::string& message);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_RECORD_H_
