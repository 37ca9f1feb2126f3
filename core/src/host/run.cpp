#include "host/run.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <optional>
#include <sstream>

#include "host/provenance.h"
#include "trajbench/numbers.h"

namespace trajbench::host {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// CPU seconds of this process, every thread (a threaded BLAS included).
double ProcessCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

// Forwards to the transcription's NLP, timing every evaluation and counting
// them, so that the harness (not the solver) knows the time spent inside the
// callbacks.
class TimedNlp final : public Nlp {
 public:
  TimedNlp(Nlp& inner, double* seconds, EvalCounts* counts)
      : inner_(inner), seconds_(seconds), counts_(counts) {}

  NlpDims dims() const noexcept override { return inner_.dims(); }
  void Bounds(double* a, double* b, double* c,
              double* d) const noexcept override {
    inner_.Bounds(a, b, c, d);
  }
  void InitialPoint(double* z) const noexcept override {
    inner_.InitialPoint(z);
  }
  void JacobianStructure(int* r, int* c) const noexcept override {
    inner_.JacobianStructure(r, c);
  }
  bool has_hessian() const noexcept override { return inner_.has_hessian(); }
  void HessianStructure(int* r, int* c) const noexcept override {
    inner_.HessianStructure(r, c);
  }
  EvalStatus EvalF(const double* z, double* f) noexcept override {
    return Time(&counts_->f, [&] { return inner_.EvalF(z, f); });
  }
  EvalStatus EvalGradF(const double* z, double* g) noexcept override {
    return Time(&counts_->grad_f, [&] { return inner_.EvalGradF(z, g); });
  }
  EvalStatus EvalG(const double* z, double* g) noexcept override {
    return Time(&counts_->g, [&] { return inner_.EvalG(z, g); });
  }
  EvalStatus EvalJacobian(const double* z, double* v) noexcept override {
    return Time(&counts_->jac, [&] { return inner_.EvalJacobian(z, v); });
  }
  EvalStatus EvalHessian(const double* z, double s, const double* l,
                         double* v) noexcept override {
    return Time(&counts_->hess, [&] { return inner_.EvalHessian(z, s, l, v); });
  }
  const char* last_error() const noexcept override {
    return inner_.last_error();
  }
  bool InitialMultipliers(Multipliers* m) const noexcept override {
    return inner_.InitialMultipliers(m);
  }
  bool Stages(StageView* view) const noexcept override {
    return inner_.Stages(view);
  }
  EvalStatus EvalDynamics(int k, const double* z, double* x) noexcept override {
    return Time(&counts_->dynamics,
                [&] { return inner_.EvalDynamics(k, z, x); });
  }

 private:
  template <class F>
  EvalStatus Time(long* count, F&& f) {
    auto start = Clock::now();
    EvalStatus s = f();
    *seconds_ += Seconds(start, Clock::now());
    ++*count;
    return s;
  }

  Nlp& inner_;
  double* seconds_;
  EvalCounts* counts_;
};

std::string Describe(const PluginRecord& p) {
  return fmt::format("{} '{}'", PluginKindName(p.kind), p.name);
}

}  // namespace

std::string CapabilityGap(const ProblemInfo& info,
                          const PluginRecord& transcription,
                          const PluginRecord& solver,
                          const RefineSettings* refine) {
  if (info.free_final_time &&
      !(transcription.capabilities & kSupportsFreeFinalTime)) {
    return Describe(transcription) + " does not support a free final time";
  }
  if (info.num_path > 0 &&
      !(transcription.capabilities & kSupportsPathConstraints)) {
    return Describe(transcription) + " does not support path constraints";
  }
  if (transcription.capabilities & kNeedsFixedInitialState) {
    for (int i = 0; i < info.nx(); ++i) {
      if (info.x0_lower[i] != info.x0_upper[i]) {
        return Describe(transcription) + " needs a fixed initial state (" +
               info.state_names[i] + "(t_0) is free)";
      }
    }
  }
  if ((solver.capabilities & kNeedsExactHessian) &&
      !(transcription.capabilities & kProvidesHessian)) {
    return Describe(solver) + " needs an exact Hessian, which " +
           Describe(transcription) + " does not provide";
  }
  if (refine != nullptr && refine->strategy == "ph") {
    auto option = [&](const char* name) {
      return std::find_if(transcription.options.begin(),
                          transcription.options.end(),
                          [&](const OptionSpec& o) { return o.name == name; });
    };
    if (option("degrees") == transcription.options.end()) {
      return Describe(transcription) +
             " takes no per-interval degrees (option 'degrees'), which the "
             "ph refinement sets";
    }
    // The degrees ph may set must be the transcription's (its declared
    // range of `degree`).
    if (auto degree = option("degree");
        degree != transcription.options.end() &&
        (refine->min_degree < degree->minimum ||
         refine->max_degree > degree->maximum)) {
      return fmt::format(
          "the ph refinement's degrees {} to {} are outside {}'s {:g} to "
          "{:g} (option 'degree')",
          refine->min_degree, refine->max_degree, Describe(transcription),
          degree->minimum, degree->maximum);
    }
  }
  return "";
}

namespace {

// One solve of the request. With `warm` (a refinement's later pass) the
// guess is that trajectory, sampled by the transcription through its
// interpolant, and the initializer is not called.
RunResult RunCell(const Registry& registry, const RunSpec& spec,
                  const Trajectory* warm) {
  RunResult r;
  r.spec = spec;
  r.load_average = LoadAverage();
  // Everything the request names must exist and be valid before anything
  // runs: these are usage errors.
  const PluginRecord& problem_rec =
      registry.Require(PluginKind::kProblem, spec.problem.name);
  const PluginRecord& trans_rec =
      registry.Require(PluginKind::kTranscription, spec.transcription.name);
  const PluginRecord& solver_rec =
      registry.Require(PluginKind::kSolver, spec.solver.name);
  const PluginRecord& init_rec =
      registry.Require(PluginKind::kInitializer, spec.initializer.name);
  struct Role {
    const char* role;
    const PluginRecord* rec;
    OptionList overrides;
  };
  const std::vector<Role> roles = {
      {"problem", &problem_rec, spec.problem.options},
      {"transcription", &trans_rec, spec.transcription.options},
      {"solver", &solver_rec, spec.solver.options},
      {"initializer", &init_rec, spec.initializer.options}};
  r.plugins = nlohmann::json::array();
  for (const Role& role : roles) {
    Options resolved = Registry::ResolveOptions(*role.rec, role.overrides);
    auto& dst = r.options[role.role];
    for (const auto& [k, v] : resolved.values()) dst[k] = v;
    for (const auto& [k, v] : resolved.extras()) dst[k] = v;
    nlohmann::json identity = role.rec->Identity();
    identity["role"] = role.role;
    r.plugins.push_back(std::move(identity));
  }

  if (!spec.knots.empty()) {
    Grid g{spec.knots};
    std::string bad = g.Validate();
    if (!bad.empty()) throw UsageError("grid: " + bad);
  }

  auto setup_start = Clock::now();
  try {
    auto problem = Registry::Create<Problem>(problem_rec, roles[0].overrides);
    const ProblemInfo& info = problem->info();
    r.state_names = info.state_names;
    r.control_names = info.control_names;
    r.x_lower = info.x_lower;
    r.x_upper = info.x_upper;
    r.u_lower = info.u_lower;
    r.u_upper = info.u_upper;
    if (info.has_reference) {
      r.reference = {{"objective", RealToJson(info.reference.objective)},
                     {"kind", ReferenceKindName(info.reference.kind)},
                     {"source", info.reference.source},
                     {"tolerance", RealToJson(info.reference.tolerance)}};
    }
    const Grid grid = ResolveGrid(spec.intervals, spec.knots, info);
    r.intervals = grid.intervals();

    // Capabilities: an unsupported cell is skipped with the reason.
    auto skip = [&](const std::string& why) {
      r.status = SolveStatus::kSkipped;
      r.native_message = why;
      return r;
    };
    if (std::string gap = CapabilityGap(info, trans_rec, solver_rec,
                                        spec.refine ? &*spec.refine : nullptr);
        !gap.empty()) {
      return skip(gap);
    }

    auto transcription =
        Registry::Create<Transcription>(trans_rec, roles[1].overrides);
    auto solver = Registry::Create<Solver>(solver_rec, roles[2].overrides);
    auto initializer =
        Registry::Create<Initializer>(init_rec, roles[3].overrides);

    auto init_start = Clock::now();
    Trajectory guess;
    std::string error;
    r.init_status = "ok";
    if (warm != nullptr) {
      guess = *warm;
    } else if (!initializer->Initialize(*problem, grid, &guess, &r.init_report,
                                        &error)) {
      r.init_error = Describe(init_rec) + " failed: " + error;
      if (!spec.init_fallback) {
        r.timing.init = Seconds(init_start, Clock::now());
        r.init_status = "failed";
        r.status = SolveStatus::kError;
        r.error = r.init_error;
        return r;
      }
      r.init_status = "fallback";
      guess =
          DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
      error.clear();
    }
    auto init_end = Clock::now();
    r.timing.init = Seconds(init_start, init_end);

    std::unique_ptr<TranscribedNlp> nlp(
        transcription->Transcribe(*problem, grid, guess, &error));
    if (nlp == nullptr) {
      r.status = SolveStatus::kError;
      r.error = Describe(trans_rec) + " failed to transcribe: " + error;
      return r;
    }
    r.nlp_dims = nlp->dims();
    {
      Multipliers start;
      r.warm_multipliers = nlp->InitialMultipliers(&start);
    }
    if (solver_rec.max_variables > 0 &&
        r.nlp_dims.n > solver_rec.max_variables) {
      return skip(fmt::format(
          "{} accepts at most {} variables; this NLP has {}",
          Describe(solver_rec), solver_rec.max_variables, r.nlp_dims.n));
    }
    r.timing.setup = Seconds(setup_start, Clock::now()) - r.timing.init;

    TimedNlp timed(*nlp, &r.timing.callback, &r.evaluations);
    SolveResult solved;
    auto solve_start = Clock::now();
    const double cpu_start = ProcessCpuSeconds();
    solver->Solve(timed, spec.settings, &solved);
    r.timing.solve = Seconds(solve_start, Clock::now());
    r.timing.solve_cpu = ProcessCpuSeconds() - cpu_start;
    r.linear_algebra = LinearAlgebra();
    r.timing.solver = r.timing.solve - r.timing.callback;
    // The guess is measured like a solution: its defect, re-simulation,
    // violations and obstacle clearance, from the trajectory alone. After
    // the solve, so that no timed phase includes it.
    r.guess_metrics = ComputeMetrics(*problem, guess, spec.metric_options);
    // A solver that cannot take this NLP (no stage view, say) skips it,
    // with its reason.
    if (solved.status == SolveStatus::kSkipped) {
      r.solver_settings = std::move(solved.settings);
      return skip(Describe(solver_rec) + ": " + solved.native_message);
    }
    r.status = solved.status;
    r.native_code = solved.native_code;
    r.native_message = solved.native_message;
    r.iterations = solved.iterations;
    r.history = std::move(solved.history);
    r.solver_settings = std::move(solved.settings);
    // A point with NaN or Inf is no solution, whatever the solver says.
    if (std::any_of(solved.z.begin(), solved.z.end(),
                    [](double v) { return !std::isfinite(v); })) {
      r.status = SolveStatus::kEvalError;
      r.error = "the solver returned a point with NaN or Inf (it reported " +
                std::string(SolveStatusName(solved.status)) + ")";
      return r;
    }

    // The harness's own figures, from the returned point only. A point of
    // the wrong size is no solution, whatever the solver says.
    if (static_cast<int>(solved.z.size()) != r.nlp_dims.n) {
      r.status = SolveStatus::kError;
      r.error =
          solved.z.empty()
              ? fmt::format("the solver returned no point (it reported {})",
                            SolveStatusName(solved.status))
              : fmt::format(
                    "the solver returned a point of {} entries for an NLP of "
                    "{} variables (it reported {})",
                    solved.z.size(), r.nlp_dims.n,
                    SolveStatusName(solved.status));
      return r;
    }
    double f = NAN;
    if (nlp->EvalF(solved.z.data(), &f) == EvalStatus::kOk) r.objective = f;
    if (nlp->ToTrajectory(solved.z.data(), &r.trajectory) != EvalStatus::kOk) {
      r.error =
          std::string("the transcription could not build the trajectory: ") +
          nlp->last_error();
      return r;
    }
    // A refinement's next pass starts from the multipliers too, where the
    // solver gives them and the transcription maps them.
    if (spec.refine && !solved.multipliers.empty() &&
        !nlp->ToDuals(solved.z.data(), solved.multipliers,
                      &r.trajectory.duals)) {
      r.trajectory.duals = Duals{};
    }
    r.metrics = ComputeMetrics(*problem, r.trajectory, spec.metric_options);
    if (info.has_analytic_solution) {
      std::vector<double> x(info.state_names.size()),
          u(info.control_names.size());
      for (double t : DenseTimes(r.trajectory)) {
        if (!problem->AnalyticSolution(t, x.data(), u.data())) break;
        r.analytic_x.insert(r.analytic_x.end(), x.begin(), x.end());
        r.analytic_u.insert(r.analytic_u.end(), u.begin(), u.end());
      }
    }
    r.tau = grid.tau;
    if (!r.trajectory.constraint_times.empty()) {
      r.mesh_errors = MeshErrors(
          r.trajectory, r.metrics,
          grid.Times(r.trajectory.initial_time(), r.trajectory.final_time()));
      // The largest; NaN if any interval could not be measured.
      if (!r.mesh_errors.empty()) {
        bool unmeasured = false;
        double worst = 0;
        for (double e : r.mesh_errors) {
          unmeasured |= std::isnan(e);
          worst = std::max(worst, e);
        }
        r.mesh_error = unmeasured ? NAN : worst;
      }
      r.mesh_violations = MeshViolations(
          r.trajectory, r.metrics,
          grid.Times(r.trajectory.initial_time(), r.trajectory.final_time()));
    }
    if ((r.status == SolveStatus::kSolved ||
         r.status == SolveStatus::kAcceptable) &&
        !r.metrics.feasible) {
      r.status_flag = fmt::format(
          "the solver reports {} but the harness measures the trajectory "
          "infeasible ({})",
          SolveStatusName(r.status), fmt::join(r.metrics.infeasible, ", "));
    }
    // The certificate: the KKT residuals at the point, with the solver's
    // multipliers where it gives them.
    const double primal_tol =
        kCertificateSlack * spec.settings.feasibility_tolerance;
    const double dual_tol =
        kCertificateSlack * spec.settings.optimality_tolerance;
    r.kkt = ComputeKkt(*nlp, solved.z.data(), &solved.multipliers, primal_tol);
    r.certified = r.kkt.error.empty() && r.kkt.primal <= primal_tol &&
                  r.kkt.stationarity <= dual_tol &&
                  r.kkt.complementarity <= dual_tol;
  } catch (const PluginError& e) {
    r.status = SolveStatus::kError;
    r.error = e.what();
  }
  return r;
}

}  // namespace

Grid ResolveGrid(int intervals, const std::vector<double>& knots,
                 const ProblemInfo& info) {
  if (!knots.empty()) return Grid{knots};
  return Grid::Uniform(intervals > 0 ? intervals : info.default_intervals);
}

void AddOption(const std::string& text, RunSpec* spec) {
  const auto [plugin, key, value] = ParsePluginOption(text);
  bool matched = false;
  for (PluginChoice* c : {&spec->problem, &spec->transcription, &spec->solver,
                          &spec->initializer}) {
    if (c->name == plugin) {
      c->options.emplace_back(key, value);
      matched = true;
    }
  }
  if (!matched) {
    throw UsageError(fmt::format(
        "option '{}' names no plugin of this run (problem {}, transcription "
        "{}, solver {}, initializer {})",
        text, spec->problem.name, spec->transcription.name, spec->solver.name,
        spec->initializer.name));
  }
}

PluginOption ParsePluginOption(const std::string& o) {
  const auto dot = o.find('.');
  const auto eq = o.find('=');
  if (dot == std::string::npos || eq == std::string::npos || dot > eq ||
      dot == 0 || eq == dot + 1) {
    throw UsageError("malformed option '" + o + "': expected plugin.key=value");
  }
  return {o.substr(0, dot), o.substr(dot + 1, eq - dot - 1), o.substr(eq + 1)};
}

namespace {

// Refinement for a violation between the points goes on while the
// violation falls to this fraction of the previous pass's or below.
constexpr double kViolationFall = 0.75;

// The mesh of a result: its grid, and its per-interval degrees where the
// transcription takes them (option `degrees`; empty, `degree` on every
// interval). Throws UsageError for degrees that are not integers.
Mesh MeshOf(const RunResult& r) {
  Mesh mesh{r.tau, {}};
  const auto options = r.options.find("transcription");
  if (mesh.tau.size() < 2 || options == r.options.end() ||
      !options->second.count("degrees")) {
    return mesh;
  }
  // The transcription read them already (its ParseIntList of the same
  // text); what fails here is a record that was not its own.
  const std::string& given = options->second.at("degrees");
  const std::string& text =
      given.empty() ? options->second.at("degree") : given;
  std::optional<std::vector<int>> degrees;
  if (!given.empty()) {
    degrees = ParseIntList(given);
  } else if (const std::optional<int> d = ParseInt(text)) {
    degrees.emplace(mesh.intervals(), *d);
  }
  if (!degrees) {
    throw UsageError(
        fmt::format("refine: the transcription's option '{}' = '{}' is not {}",
                    given.empty() ? "degree" : "degrees", text,
                    given.empty() ? "an integer" : "a list of integers"));
  }
  mesh.degrees = *std::move(degrees);
  return mesh;
}

// The refinement loop (RunSpec::refine) after the first pass `r`: each pass
// changes the mesh by the strategy (HMesh, PhMesh) where the error is
// above the tolerance and solves again from the previous solution. The last
// pass becomes the result; the first pass's initial guess stays the run's.
void Refine(const Registry& registry, RunResult* result) {
  RunResult& r = *result;
  const RefineSettings settings = *r.spec.refine;
  const RunSpec request = r.spec;
  RunSpec spec = request;
  RefineOutcome out;
  Lineage lineage;  // The h strategy's, of the current mesh.
  const double feasibility = request.metric_options.feasibility_tolerance;
  double previous_violation = NAN;
  for (int pass = 1;; ++pass) {
    const Mesh mesh = MeshOf(r);
    // The intervals whose bounds or path constraints fail between the
    // points: refined too, since the mesh error measures the dynamics only.
    std::vector<char> violating(r.mesh_violations.size(), 0);
    double violation = 0;
    for (size_t j = 0; j < violating.size(); ++j) {
      violating[j] = r.mesh_violations[j] > feasibility;
      violation = std::max(violation, r.mesh_violations[j]);
    }
    const bool any_violating =
        std::find(violating.begin(), violating.end(), 1) != violating.end();
    const double time = r.timing.setup + r.timing.init + r.timing.solve;
    out.time += time;
    nlohmann::json record = {
        {"pass", pass},
        {"intervals", r.intervals},
        {"knots", r.tau},
        {"variables", r.nlp_dims.n},
        {"status", SolveStatusName(r.status)},
        {"objective", RealToJson(r.objective)},
        {"mesh_error", RealToJson(r.mesh_error)},
        {"violation", r.mesh_violations.empty() ? nlohmann::json(nullptr)
                                                : RealToJson(violation)},
        {"iterations", r.iterations},
        {"warm_multipliers", r.warm_multipliers},
        {"time", time}};
    if (!mesh.degrees.empty()) record["degrees"] = mesh.degrees;
    out.passes.push_back(std::move(record));
    if (r.status != SolveStatus::kSolved &&
        r.status != SolveStatus::kAcceptable) {
      out.stop = SolveStatusName(r.status);
      break;
    }
    // A solved pass without a trajectory (ToTrajectory failed): r.error.
    if (!r.error.empty()) {
      out.stop = "error";
      break;
    }
    if (r.trajectory.constraint_times.empty()) {
      out.stop = "not_collocation";
      break;
    }
    if (r.mesh_errors.empty()) {
      out.stop = "no_mesh_error";
      break;
    }
    if (r.mesh_error <= settings.tolerance) {
      if (!any_violating) {
        out.converged = true;
        out.stop = "tolerance";
        break;
      }
      // Splitting need not shrink an overshoot: an interpolant across a
      // control's jump overshoots by a fraction of the jump whatever the
      // interval's length, until the jump falls at a knot. Refinement for
      // the violation goes on while it falls by a quarter or more from one
      // pass to the next (a first pass, with none before it, gets one try):
      // an overshoot across a jump stays about the same (ratios near 1),
      // a converging one falls faster (goddard-rocket under ph: 0.51, then
      // 0.014; a halving rule stopped it at the 0.51).
      if (!std::isnan(previous_violation) &&
          !(violation <= kViolationFall * previous_violation)) {
        out.stop = "violation_between";
        break;
      }
    }
    previous_violation = violation;
    if (pass >= settings.max_passes) {
      out.stop = "max_passes";
      break;
    }
    const Mesh next =
        settings.strategy == "ph"
            ? PhMesh(mesh, r.mesh_errors, violating, settings)
            : HMesh(mesh, r.mesh_errors, violating, settings.tolerance,
                    settings.max_intervals, &lineage);
    if (next == mesh) {
      out.stop = "max_intervals";
      break;
    }
    spec.knots = next.tau;
    if (!next.degrees.empty()) {
      OptionList& options = spec.transcription.options;
      std::erase_if(options,
                    [](const auto& o) { return o.first == "degrees"; });
      options.emplace_back("degrees",
                           fmt::format("{}", fmt::join(next.degrees, ",")));
    }
    RunResult following = RunCell(registry, spec, &r.trajectory);
    following.spec = request;
    following.init_status = std::move(r.init_status);
    following.init_error = std::move(r.init_error);
    following.init_report = std::move(r.init_report);
    following.guess_metrics = std::move(r.guess_metrics);
    r = std::move(following);
  }
  r.refine = std::move(out);
}

}  // namespace

RunResult RunOne(const Registry& registry, const RunSpec& spec) {
  RunResult r = RunCell(registry, spec, nullptr);
  if (spec.refine) Refine(registry, &r);
  std::optional<bool> certified;
  if (!r.kkt.multipliers.empty()) certified = r.certified;
  r.verdict =
      JudgeRun({SolveStatusName(r.status), r.metrics.feasible, certified,
                r.metrics.objective_gap, spec.gap_tolerance});
  return r;
}

void SetSpecFields(const RunSpec& spec, RunRecord* record) {
  auto options = [](const OptionList& list) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [k, v] : list) j[k] = v;
    return j;
  };
  RunRecord& d = *record;
  d.Set(Field::problem, spec.problem.name);
  d.Set(Field::problem_params, options(spec.problem.options));
  d.Set(Field::transcription, spec.transcription.name);
  d.Set(Field::transcription_options, options(spec.transcription.options));
  d.Set(Field::solver, spec.solver.name);
  d.Set(Field::solver_options, options(spec.solver.options));
  d.Set(Field::initializer, spec.initializer.name);
  d.Set(Field::initializer_options, options(spec.initializer.options));
  if (spec.intervals > 0) d.Set(Field::intervals, spec.intervals);
  d.Set(Field::knots, spec.knots.empty() ? nlohmann::json(nullptr)
                                         : nlohmann::json(spec.knots));
  const SolveSettings& s = spec.settings;
  d.Set(Field::optimality_tolerance, s.optimality_tolerance);
  d.Set(Field::feasibility_tolerance, s.feasibility_tolerance);
  d.Set(Field::max_iterations, s.max_iterations);
  d.Set(Field::solver_time_limit, s.max_wall_time);
  const MetricOptions& m = spec.metric_options;
  d.Set(Field::metric_feasibility_tolerance, m.feasibility_tolerance);
  d.Set(Field::continuity_tolerance, m.continuity_tolerance);
  d.Set(Field::resimulation_tolerance, m.resimulation_tolerance);
  d.Set(Field::gap_tolerance, spec.gap_tolerance);
  d.Set(Field::init_fallback, spec.init_fallback);
  d.Set(Field::refine, spec.refine ? spec.refine->ToJson() : nlohmann::json());
}

RunRecord MakeRecord(const RunResult& r, bool with_trajectory) {
  RunRecord d;
  SetSpecFields(r.spec, &d);
  const Metrics& m = r.metrics;
  d.Set(Field::intervals, r.intervals);
  d.Set(Field::certificate_slack, kCertificateSlack);
  d.Set(Field::status, std::string(SolveStatusName(r.status)));
  d.Set(Field::native_status, r.native_code);
  d.Set(Field::native_message, r.native_message);
  d.Set(Field::status_flag, r.status_flag);
  d.Set(Field::verdict, std::string(VerdictName(r.verdict)));
  d.Set(Field::success, r.verdict == Verdict::kSuccess);
  d.Set(Field::error, r.error);
  d.Set(Field::metric_error, m.error);
  d.Set(Field::feasible, m.feasible);
  d.Set(Field::infeasible_parts,
        fmt::format("{}", fmt::join(m.infeasible, ",")));
  // No residuals (no point, or the NLP failed there): certified is null.
  if (!r.kkt.multipliers.empty()) d.Set(Field::certified, r.certified);
  d.Set(Field::kkt_primal, r.kkt.primal);
  d.Set(Field::kkt_stationarity, r.kkt.stationarity);
  d.Set(Field::kkt_complementarity, r.kkt.complementarity);
  d.Set(Field::kkt_multipliers, r.kkt.multipliers);
  d.Set(Field::kkt_error, r.kkt.error);
  d.Set(Field::objective, r.objective);
  if (!r.trajectory.t.empty()) d.Set(Field::final_time, r.trajectory.t.back());
  d.Set(Field::objective_true, m.objective_true);
  d.Set(Field::objective_gap, m.objective_gap);
  d.Set(Field::defect_max, m.defect_max);
  d.Set(Field::dense_defect_max, m.dense_defect_max);
  d.Set(Field::collocation_error, m.collocation_error);
  d.Set(Field::mesh_error, r.mesh_error);
  d.Set(Field::resim_error, m.resim_error);
  d.Set(Field::resim_final_error, m.resim_final_error);
  d.Set(Field::continuity_gap, m.continuity_gap);
  d.Set(Field::bound_violation_points, m.bound_violation_points);
  d.Set(Field::bound_violation, m.bound_violation);
  d.Set(Field::path_violation, m.path_violation);
  d.Set(Field::clearance_min, m.clearance_min);
  d.Set(Field::boundary_violation, m.boundary_violation);
  d.Set(Field::state_error, m.state_error);
  d.Set(Field::control_error, m.control_error);
  if (r.reference.is_object()) {
    d.Set(Field::reference_objective,
          r.reference.value("objective", nlohmann::json()));
    d.Set(Field::reference_kind, r.reference.value("kind", ""));
    d.Set(Field::reference_source, r.reference.value("source", ""));
    d.Set(Field::reference_tolerance,
          r.reference.value("tolerance", nlohmann::json()));
  }
  d.Set(Field::init_status, r.init_status);
  d.Set(Field::init_error, r.init_error);
  const Metrics& g = r.guess_metrics;
  d.Set(Field::guess_feasible, g.feasible);
  d.Set(Field::guess_objective_true, g.objective_true);
  d.Set(Field::guess_dense_defect_max, g.dense_defect_max);
  d.Set(Field::guess_resim_error, g.resim_error);
  d.Set(Field::guess_bound_violation, g.bound_violation);
  d.Set(Field::guess_path_violation, g.path_violation);
  d.Set(Field::guess_boundary_violation, g.boundary_violation);
  d.Set(Field::guess_clearance_min, g.clearance_min);
  d.Set(Field::guess_metric_error, g.error);
  nlohmann::json report = nlohmann::json::object();
  for (const auto& [k, v] : r.init_report.figures) {
    report[k] = std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
  }
  for (const auto& [k, v] : r.init_report.notes) report[k] = v;
  d.Set(Field::init_report, report);
  d.Set(Field::iterations, r.iterations);
  d.Set(Field::setup_time, r.timing.setup);
  d.Set(Field::init_time, r.timing.init);
  d.Set(Field::solve_time, r.timing.solve);
  d.Set(Field::solve_cpu_time, r.timing.solve_cpu);
  d.Set(Field::callback_time, r.timing.callback);
  d.Set(Field::solver_time, r.timing.solver);
  d.Set(Field::eval_f, r.evaluations.f);
  d.Set(Field::eval_grad_f, r.evaluations.grad_f);
  d.Set(Field::eval_g, r.evaluations.g);
  d.Set(Field::eval_jacobian, r.evaluations.jac);
  d.Set(Field::eval_hessian, r.evaluations.hess);
  d.Set(Field::eval_dynamics, r.evaluations.dynamics);
  d.Set(Field::nlp_variables, r.nlp_dims.n);
  d.Set(Field::nlp_constraints, r.nlp_dims.m);
  d.Set(Field::nlp_jacobian_nonzeros, r.nlp_dims.nnz_jac);
  d.Set(Field::nlp_hessian_nonzeros, r.nlp_dims.nnz_hess);
  if (r.refine) {
    d.Set(Field::refine_converged, r.refine->converged);
    d.Set(Field::refine_stop, r.refine->stop);
    d.Set(Field::refine_passes, r.refine->passes);
    d.Set(Field::refine_time, r.refine->time);
  }
  d.Set(Field::resolved_options, r.options);
  nlohmann::json solver_settings = nlohmann::json::object();
  for (const auto& [k, v] : r.solver_settings) solver_settings[k] = v;
  d.Set(Field::solver_settings, solver_settings);
  d.Set(Field::plugins, r.plugins);
  d.Set(Field::linear_algebra, r.linear_algebra);
  d.Set(Field::load_average, r.load_average);
  d.history = r.history;
  if (with_trajectory) d.trajectory = TrajectoryJson(r);
  return d;
}

nlohmann::json ToJson(const RunResult& result, bool with_trajectory) {
  nlohmann::json j = RecordToJson(MakeRecord(result, with_trajectory),
                                  {FieldOrigin::kSpec, FieldOrigin::kRun});
  j["provenance"] = Provenance();
  return j;
}

std::vector<double> DenseTimes(const Trajectory& t) {
  std::vector<double> times;
  if (t.t.empty() || !t.Validate().empty()) return times;
  const int intervals = t.num_knots() - 1;
  const int per =
      std::clamp(kDensePoints / std::max(intervals, 1), 1, kDenseSamples);
  for (int k = 0; k < intervals; ++k) {
    for (int s = 0; s < per; ++s) {
      times.push_back(t.t[k] + (t.t[k + 1] - t.t[k]) * s / per);
    }
  }
  times.push_back(t.t.back());
  return times;
}

nlohmann::json TrajectoryJson(const RunResult& r) {
  const Trajectory& t = r.trajectory;
  if (t.t.empty()) return nullptr;
  // Infinite bounds as null (JSON has no infinity).
  auto bounds = [](const std::vector<double>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (double b : v) {
      a.push_back(std::isfinite(b) ? nlohmann::json(b) : nlohmann::json());
    }
    return a;
  };
  nlohmann::json j = {{"nx", t.nx},
                      {"nu", t.nu},
                      {"t", t.t},
                      {"x", t.x},
                      {"u", t.u},
                      {"state_names", r.state_names},
                      {"control_names", r.control_names},
                      {"bounds",
                       {{"x_lower", bounds(r.x_lower)},
                        {"x_upper", bounds(r.x_upper)},
                        {"u_lower", bounds(r.u_lower)},
                        {"u_upper", bounds(r.u_upper)}}}};
  const std::vector<double> times = DenseTimes(t);
  std::vector<double> dx, du, x(t.nx), u(t.nu);
  for (double time : times) {
    t.State(time, x.data());
    t.Control(time, u.data());
    dx.insert(dx.end(), x.begin(), x.end());
    du.insert(du.end(), u.begin(), u.end());
  }
  j["dense_t"] = times;
  j["dense_x"] = dx;
  j["dense_u"] = du;
  if (r.analytic_x.size() == times.size() * t.nx &&
      r.analytic_u.size() == times.size() * t.nu && !times.empty()) {
    j["analytic_x"] = r.analytic_x;
    j["analytic_u"] = r.analytic_u;
  }
  return j;
}

std::string ToText(const RunResult& r) {
  const Metrics& m = r.metrics;
  auto g = [](double v) {
    return std::isnan(v) ? std::string("-") : fmt::format("{:.6g}", v);
  };
  std::ostringstream s;
  s << fmt::format("{} / {} / {} / {}, N = {}\n", r.spec.problem.name,
                   r.spec.transcription.name, r.spec.solver.name,
                   r.spec.initializer.name, r.intervals);
  s << fmt::format(
      "  status             {} (native {}: {}){}\n", SolveStatusName(r.status),
      r.native_code, r.native_message,
      r.metrics.feasible
          ? ", feasible"
          : fmt::format(", not feasible ({})", fmt::join(m.infeasible, ", ")));
  s << fmt::format("  verdict            {}\n", VerdictName(r.verdict));
  if (!r.kkt.multipliers.empty()) {
    s << fmt::format(
        "  KKT residuals      primal {}, stationarity {}, complementarity {} "
        "({} multipliers; {})\n",
        g(r.kkt.primal), g(r.kkt.stationarity), g(r.kkt.complementarity),
        r.kkt.multipliers, r.certified ? "certified" : "not certified");
  }
  if (!r.status_flag.empty())
    s << "  WARNING            " << r.status_flag << "\n";
  if (!r.error.empty()) s << "  error              " << r.error << "\n";
  if (!m.error.empty()) s << "  metric error       " << m.error << "\n";
  s << fmt::format("  objective          {}\n", g(r.objective));
  s << fmt::format("  objective_true     {}\n", g(m.objective_true));
  s << fmt::format("  objective_gap      {}\n", g(m.objective_gap));
  s << fmt::format("  defect_max         {}\n", g(m.defect_max));
  s << fmt::format("  dense_defect_max   {}\n", g(m.dense_defect_max));
  s << fmt::format("  collocation_error  {}\n", g(m.collocation_error));
  s << fmt::format("  mesh_error         {}\n", g(r.mesh_error));
  s << fmt::format("  resim_error        {} (final conditions {})\n",
                   g(m.resim_error), g(m.resim_final_error));
  s << fmt::format("  continuity_gap     {}\n", g(m.continuity_gap));
  s << fmt::format(
      "  violations         bounds {} (between points {}), path {}, "
      "boundary {}\n",
      g(m.bound_violation_points), g(m.bound_violation), g(m.path_violation),
      g(m.boundary_violation));
  s << fmt::format("  analytic errors    state {}, control {}\n",
                   g(m.state_error), g(m.control_error));
  if (!std::isnan(m.clearance_min))
    s << fmt::format("  clearance_min      {}\n", g(m.clearance_min));
  s << fmt::format(
      "  initial guess      {}{}: dense defect {}, resim {}, "
      "path {}, clearance {}\n",
      r.init_status, r.init_error.empty() ? "" : " (" + r.init_error + ")",
      g(r.guess_metrics.dense_defect_max), g(r.guess_metrics.resim_error),
      g(r.guess_metrics.path_violation), g(r.guess_metrics.clearance_min));
  for (const auto& [k, v] : r.init_report.figures)
    s << fmt::format("    {:<16} {}\n", k, g(v));
  for (const auto& [k, v] : r.init_report.notes)
    s << fmt::format("    {:<16} {}\n", k, v);
  s << fmt::format("  iterations         {}\n", r.iterations);
  s << fmt::format(
      "  time [s]           setup {:.4f}, init {:.4f}, solve {:.4f} "
      "(callbacks {:.4f}, solver {:.4f})\n",
      r.timing.setup, r.timing.init, r.timing.solve, r.timing.callback,
      r.timing.solver);
  s << fmt::format("  NLP                {} variables, {} constraints\n",
                   r.nlp_dims.n, r.nlp_dims.m);
  if (r.refine) {
    s << fmt::format("  refinement         {} after {} passes ({}), {:.4f} s\n",
                     r.refine->converged ? "converged" : "not converged",
                     r.refine->passes.size(), r.refine->stop, r.refine->time);
    for (const nlohmann::json& p : r.refine->passes) {
      s << fmt::format(
          "    pass {:<3} N = {:<5} {:>6} variables  {:<15} objective {} "
          "mesh_error {}  {} iterations\n",
          p["pass"].get<int>(), p["intervals"].get<int>(),
          p["variables"].get<int>(), p["status"].get<std::string>(),
          g(RealFromJson(p["objective"])), g(RealFromJson(p["mesh_error"])),
          p["iterations"].get<int>());
    }
  }
  return s.str();
}

}  // namespace trajbench::host
