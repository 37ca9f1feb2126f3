// Every transcription of the build (every value of each of its choice
// options) over every problem of the build plus test models that exercise
// free final time, path constraints, time-dependent dynamics and nonlinear
// costs: NLP dimensions, a structure fixed across evaluations, exact
// Jacobians and Hessians against central differences (relative 1e-6), and
// the trajectory's defect at its constraint points against the NLP's
// constraint values.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <random>

#include "host/conformance.h"
#include "host/run.h"
#include "test_util.h"
#include "trajbench/derivative_check.h"
#include "trajbench/lagrange.h"
#include "trajbench/stage_view.h"

// Every heap allocation of the process goes through malloc (operator new,
// Eigen's aligned_malloc), here counted while g_counting is set: the NLP
// contract (nlp.h) is that evaluations allocate nothing.
static std::atomic<long> g_allocations{0};
static std::atomic<bool> g_counting{false};
#if defined(__SANITIZE_ADDRESS__)
// AddressSanitizer owns malloc (and would run after a replacement that it
// has not initialized yet): its allocator's hook counts instead. Declared
// here as the sanitizer runtime exports it (GCC ships no header for it).
extern "C" int __sanitizer_install_malloc_and_free_hooks(
    void (*malloc_hook)(const volatile void*, std::size_t),
    void (*free_hook)(const volatile void*));
static void CountAllocation(const volatile void*, std::size_t) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
}
static void IgnoreFree(const volatile void*) {}
[[maybe_unused]] static const int g_hooks_installed =
    __sanitizer_install_malloc_and_free_hooks(CountAllocation, IgnoreFree);
#else
// glibc's own entry point does the work.
extern "C" void* __libc_malloc(std::size_t);
extern "C" void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(n);
}
#endif

namespace trajbench {
namespace {

using testing::BuildRegistry;

struct Variant {
  std::string transcription;
  host::OptionList options;
  std::string Name() const {
    std::string n = transcription;
    for (const auto& [k, v] : options) n += "_" + v;
    for (char& c : n) {
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    }
    return n;
  }
};

// Every transcription with every combination of its choice options.
std::vector<Variant> AllVariants() {
  std::vector<Variant> out;
  for (const auto& p : BuildRegistry().plugins()) {
    if (p.kind != PluginKind::kTranscription) continue;
    std::vector<Variant> partial = {{p.name, {}}};
    for (const OptionSpec& o : p.options) {
      if (o.choices.empty()) continue;
      std::vector<Variant> next;
      for (const Variant& v : partial) {
        for (const std::string& c : o.choices) {
          Variant w = v;
          w.options.emplace_back(o.name, c);
          next.push_back(w);
        }
      }
      partial = next;
    }
    out.insert(out.end(), partial.begin(), partial.end());
    // A degree per interval, where a transcription takes them: "mixed" is
    // replaced by degrees 2, 5, 3, 7, ... on the grid of the case (Build).
    for (const OptionSpec& o : p.options) {
      if (o.name != "degrees") continue;
      for (Variant v : partial) {
        v.options.emplace_back("degrees", "mixed");
        out.push_back(v);
      }
    }
    // Several steps per interval, where a transcription has them (the
    // shooting integrators' substeps chain stages across steps).
    bool substeps = false;
    for (const OptionSpec& o : p.options) substeps |= o.name == "substeps";
    if (!substeps) continue;
    for (Variant v : partial) {
      v.options.emplace_back("substeps", "3");
      out.push_back(v);
    }
  }
  return out;
}

// Every problem of the build, the test models (tests/test_models.h) among
// them.
struct ProblemCase {
  std::string name;
  std::shared_ptr<const Problem> problem;
};

std::vector<ProblemCase> AllProblems() {
  std::vector<ProblemCase> out;
  for (const std::string& name : testing::ProblemNames()) {
    std::shared_ptr<Problem> p = host::Registry::Create<Problem>(
        BuildRegistry().Require(PluginKind::kProblem, name), {});
    out.push_back({name, p});
  }
  return out;
}

// A non-uniform grid: nothing may assume equal steps.
Grid Stretched(int n) {
  Grid g = Grid::Uniform(n);
  for (double& tau : g.tau) tau = tau * tau * (3 - 2 * tau);
  return g;
}

struct Case {
  Variant variant;
  ProblemCase problem;
};

// Where a cell's derivatives are compared against central differences
// (EvaluationFor below): by default on the 6-interval stretched grid of the
// fixture, at random points about the NLP's initial point.
struct Evaluation {
  int intervals = 6;
  double noise = 0.3;                   // Standard deviation of the points.
  host::OptionList problem_parameters;  // Over the problem's defaults.
  bool IsDefault() const {
    return intervals == 6 && noise == 0.3 && problem_parameters.empty();
  }
};

class TranscriptionConformance : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    const Case& c = GetParam();
    const ProblemInfo& info = c.problem.problem->info();
    const auto& rec = BuildRegistry().Require(PluginKind::kTranscription,
                                              c.variant.transcription);
    if (rec.capabilities & kNeedsFixedInitialState) {
      for (int i = 0; i < info.nx(); ++i) {
        if (info.x0_lower[i] != info.x0_upper[i]) {
          GTEST_SKIP() << rec.name << " needs a fixed initial state";
        }
      }
    }
    Build(c.problem.problem, c.variant.options, 6);
  }

  // Transcribes `problem` with the variant's transcription and `options` on
  // the stretched grid of `intervals`, from the problem's default guess.
  void Build(std::shared_ptr<const Problem> problem, host::OptionList options,
             int intervals) {
    problem_ = std::move(problem);
    for (auto& [key, value] : options) {
      if (key != "degrees" || value != "mixed") continue;
      const int cycle[] = {2, 5, 3, 7};
      value.clear();
      for (int k = 0; k < intervals; ++k) {
        value += (k ? "," : "") + std::to_string(cycle[k % 4]);
      }
    }
    transcription_ = host::Registry::Create<Transcription>(
        BuildRegistry().Require(PluginKind::kTranscription,
                                GetParam().variant.transcription),
        options);
    const ProblemInfo& info = problem_->info();
    grid_ = Stretched(intervals);
    Trajectory guess =
        DefaultGuess(info, grid_.Times(info.initial_time, info.final_time));
    std::string error;
    nlp_.reset(transcription_->Transcribe(*problem_, grid_, guess, &error));
    ASSERT_NE(nlp_, nullptr) << error;
  }

  // A random point near the initial point (t_f, if free, stays positive).
  std::vector<double> RandomPoint(std::mt19937& rng) const {
    const NlpDims d = nlp_->dims();
    std::vector<double> z(d.n);
    nlp_->InitialPoint(z.data());
    std::normal_distribution<double> noise(0.0, noise_);
    for (double& v : z) v += noise(rng);
    // Inside the variable bounds, where solvers evaluate: a problem need not
    // be finite outside them (the Goddard rocket's drag exp(-500 (h - 1))
    // overflows for h < 1 - 1.4).
    std::vector<double> zl(d.n), zu(d.n), gl(d.m), gu(d.m);
    nlp_->Bounds(zl.data(), zu.data(), gl.data(), gu.data());
    for (int i = 0; i < d.n; ++i) z[i] = std::clamp(z[i], zl[i], zu[i]);
    return z;
  }

  // Values beyond 1e6 (a simulation that has exploded but not overflowed)
  // leave central differences no significant digits.
  static bool Moderate(double f, const std::vector<double>& g) {
    if (!(std::abs(f) < 1e6)) return false;
    for (double v : g) {
      if (!(std::abs(v) < 1e6)) return false;
    }
    return true;
  }

  // A random point at which the NLP evaluates (up to 50 draws): shooting
  // simulates the states, which may leave the bounds and overflow (the
  // Goddard rocket below h = 1), and implicit integrators may fail their
  // Newton solve (the acrobot); such a point is an evaluation error by
  // design, and no place to compare derivatives.
  std::vector<double> EvaluablePoint(std::mt19937& rng) const {
    const NlpDims d = nlp_->dims();
    std::vector<double> z, g(d.m), grad(d.n), jac(d.nnz_jac);
    for (int attempt = 0; attempt < 50; ++attempt) {
      z = RandomPoint(rng);
      double f;
      if (nlp_->EvalF(z.data(), &f) == EvalStatus::kOk &&
          nlp_->EvalGradF(z.data(), grad.data()) == EvalStatus::kOk &&
          nlp_->EvalG(z.data(), g.data()) == EvalStatus::kOk &&
          nlp_->EvalJacobian(z.data(), jac.data()) == EvalStatus::kOk &&
          Moderate(f, g)) {
        return z;
      }
    }
    return z;
  }

  // Orthogonal collocation: at a collocated point t_i of interval k (a
  // constraint time), the Lagrange state's slope is sum_j l_j'(t_i) x_j =
  // (2 / h_k) sum_j D_ij x_j, so x'(t_i) - f_i = (2 / h_k) D_r for the
  // point's defect row D_r = sum_j D_ij x_j - (h_k / 2) f_i; interval k's
  // rows lead stage k in the order of its collocated points. A Lobatto
  // interval's last point is the next interval's first, where the
  // trajectory's slope is the next polynomial's: checked there.
  void ExpectCollocatedDefects(bool gauss) {
    const ProblemInfo& info = problem_->info();
    const int nx = info.nx(), nu = info.nu(), w = nx + nu;
    std::mt19937 rng(11);
    std::vector<double> z = RandomPoint(rng);
    Trajectory tr;
    ASSERT_EQ(nlp_->ToTrajectory(z.data(), &tr), EvalStatus::kOk)
        << nlp_->last_error();
    if (gauss) {
      // Put every interval's end state, which the quadrature row fixes, on
      // the degree-p polynomial through the others (where the quadrature
      // row holds it is there), so that the interpolant through all of the
      // interval's knots is that polynomial.
      const int N = static_cast<int>(tr.segment_start.size());
      for (int k = 0; k < N; ++k) {
        const int first = tr.segment_start[k];
        const int last = tr.SegmentEnd(k);
        const int n = last - first;
        std::vector<double> wb(n), l(n);
        BarycentricWeights(&tr.t[first], n, wb.data());
        LagrangeBasis(&tr.t[first], wb.data(), n, tr.t[last], l.data(),
                      nullptr);
        for (int i = 0; i < nx; ++i) {
          double v = 0;
          for (int j = 0; j < n; ++j) v += l[j] * z[(first + j) * w + i];
          z[last * w + i] = v;
        }
        ASSERT_EQ(nlp_->ToTrajectory(z.data(), &tr), EvalStatus::kOk);
      }
    }
    ASSERT_EQ(tr.Validate(), "");
    ASSERT_EQ(static_cast<int>(tr.segment_start.size()), grid_.intervals());
    std::vector<double> g(nlp_->dims().m);
    ASSERT_EQ(nlp_->EvalG(z.data(), g.data()), EvalStatus::kOk);
    StageView view;
    ASSERT_TRUE(nlp_->Stages(&view));
    std::vector<double> x(nx), xd(nx), u(nu), f(nx);
    int checked = 0;
    for (int k = 0; k < grid_.intervals(); ++k) {
      const int first = tr.segment_start[k];
      const int last = tr.SegmentEnd(k);
      const double h = tr.t[last] - tr.t[first];
      int block = 0;
      for (int j = first; j <= last; ++j) {
        const double t = tr.t[j];
        if (std::find(tr.constraint_times.begin(), tr.constraint_times.end(),
                      t) == tr.constraint_times.end()) {
          continue;
        }
        const int row = view.row_begin[k] + nx * block++;
        if (j == last && k + 1 < grid_.intervals()) continue;
        tr.State(t, x.data());
        tr.StateRate(t, xd.data());
        tr.Control(t, u.data());
        ASSERT_EQ(problem_->Dynamics(t, x.data(), u.data(), f.data(), nullptr),
                  EvalStatus::kOk);
        for (int i = 0; i < nx; ++i) {
          const double expected = 2 * g[row + i] / h;
          EXPECT_NEAR(xd[i] - f[i], expected,
                      1e-9 * std::max(1.0, std::abs(expected)))
              << "interval " << k << ", knot " << j << ", state " << i;
        }
        ++checked;
      }
    }
    EXPECT_GE(checked, grid_.intervals());
  }

  std::shared_ptr<const Problem> problem_;
  host::Instance<Transcription> transcription_;
  Grid grid_;
  double noise_ = 0.3;
  std::unique_ptr<TranscribedNlp> nlp_;
};

// The structure check of host/conformance.h (that of `trajbench check`),
// at an evaluable point.
TEST_P(TranscriptionConformance, StructureIsFixedAndWellFormed) {
  std::mt19937 rng(3);
  const std::vector<double> z = EvaluablePoint(rng);
  EXPECT_EQ(host::CheckNlpStructure(*nlp_, z), "");
}

// Every transcription with a stage structure declares it (CheckNlpStructure
// above checks it against the Jacobian and the Hessian): N + 1 stages, one
// per knot, with rows; single shooting, whose rows all depend on every
// control, declares none. Giving a staged NLP its view again changes no
// row, and a variable order out of stage is refused, naming the variable.
TEST_P(TranscriptionConformance, StageViewWhereTheStructureHasOne) {
  const Case& c = GetParam();
  StageView view;
  if (c.variant.transcription == "single-shooting") {
    EXPECT_FALSE(nlp_->Stages(&view));
    return;
  }
  ASSERT_TRUE(nlp_->Stages(&view)) << c.variant.transcription;
  const NlpDims d = nlp_->dims();
  EXPECT_EQ(view.num_stages(), grid_.intervals() + 1);
  const ProblemInfo& info = c.problem.problem->info();
  EXPECT_EQ(d.n - view.var_begin.back(), info.free_final_time ? 1 : 0);
  for (int k = 0; k < view.num_stages(); ++k) {
    EXPECT_GE(view.var_begin[k + 1] - view.var_begin[k], info.nx())
        << "stage " << k;
  }
  std::vector<int> var_stage(d.n, -1);
  for (int k = 0; k < view.num_stages(); ++k) {
    for (int j = view.var_begin[k]; j < view.var_begin[k + 1]; ++j) {
      var_stage[j] = k;
    }
  }
  std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
  nlp_->JacobianStructure(rows.data(), cols.data());
  // A second NLP of the same cell, to give its view again.
  auto fresh = [&] {
    const ProblemInfo& pi = problem_->info();
    const Trajectory guess =
        DefaultGuess(pi, grid_.Times(pi.initial_time, pi.final_time));
    std::string error;
    std::unique_ptr<TranscribedNlp> n(
        transcription_->Transcribe(*problem_, grid_, guess, &error));
    EXPECT_NE(n, nullptr) << error;
    return n;
  };
  auto again = WithStages(fresh(), var_stage);
  StageView same;
  ASSERT_TRUE(again->Stages(&same));
  EXPECT_EQ(same.var_begin, view.var_begin);
  EXPECT_EQ(same.row_begin, view.row_begin);
  std::vector<int> rows2(d.nnz_jac), cols2(d.nnz_jac);
  again->JacobianStructure(rows2.data(), cols2.data());
  EXPECT_EQ(rows2, rows);
  std::swap(var_stage[0], var_stage[view.var_begin[2]]);
  try {
    WithStages(fresh(), var_stage);
    ADD_FAILURE() << "a variable order out of stage was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("WithStages: variable 0 "),
              std::string::npos)
        << e.what();
  }
}

// Multiple shooting declares its continuity rows as explicit dynamics
// (StageView): at an evaluable point each stage's EvalDynamics is the state
// of the next stage minus its rows' values, and those rows' entries for
// their own state variable are 1. No other transcription declares them
// (their rows are implicit in the next state: collocation).
TEST_P(TranscriptionConformance, ExplicitDynamicsMatchTheirRows) {
  const Case& c = GetParam();
  StageView view;
  if (!nlp_->Stages(&view)) return;  // Single shooting: checked above.
  if (c.variant.transcription != "multiple-shooting") {
    EXPECT_FALSE(view.has_dynamics());
    std::vector<double> x(1);
    std::mt19937 rng(5);
    const std::vector<double> z = EvaluablePoint(rng);
    EXPECT_EQ(nlp_->EvalDynamics(0, z.data(), x.data()), EvalStatus::kFatal);
    return;
  }
  const int nx = c.problem.problem->info().nx();
  ASSERT_EQ(view.num_states, nx);
  ASSERT_EQ(static_cast<int>(view.dynamics_row.size()), view.num_stages() - 1);
  std::mt19937 rng(5);
  const std::vector<double> z = EvaluablePoint(rng);
  const NlpDims d = nlp_->dims();
  std::vector<double> g(d.m), x(nx), jac(d.nnz_jac);
  std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
  nlp_->JacobianStructure(rows.data(), cols.data());
  ASSERT_EQ(nlp_->EvalG(z.data(), g.data()), EvalStatus::kOk);
  ASSERT_EQ(nlp_->EvalJacobian(z.data(), jac.data()), EvalStatus::kOk);
  std::vector<int> own(d.m, -1);  // Row -> the variable of its state.
  for (int k = 0; k + 1 < view.num_stages(); ++k) {
    ASSERT_EQ(nlp_->EvalDynamics(k, z.data(), x.data()), EvalStatus::kOk)
        << nlp_->last_error();
    for (int i = 0; i < nx; ++i) {
      const int r = view.dynamics_row[k] + i, j = view.var_begin[k + 1] + i;
      own[r] = j;
      EXPECT_NEAR(x[i], z[j] - g[r], 1e-13 * std::max(1.0, std::abs(x[i])))
          << "stage " << k << ", state " << i;
    }
  }
  int ones = 0;
  for (int e = 0; e < d.nnz_jac; ++e) {
    if (own[rows[e]] != cols[e]) continue;
    EXPECT_EQ(jac[e], 1.0) << "row " << rows[e];
    ++ones;
  }
  EXPECT_EQ(ones, nx * (view.num_stages() - 1));
  EXPECT_EQ(nlp_->EvalDynamics(view.num_stages() - 1, z.data(), x.data()),
            EvalStatus::kFatal);
}

std::string OptionOf(const Case& c, const std::string& key) {
  for (const auto& [k, v] : c.variant.options) {
    if (k == key) return v;
  }
  return "";
}

// Where the differences of a cell mean something. At the default
// evaluation (6 stretched intervals: steps of 0.074, 0.185 and 0.241 T,
// random points of standard deviation 0.3 about the initial point) central
// differences cannot confirm every cell; these get an evaluation where the
// integration is well-posed, with the measured cause (re-measure them at
// the default with TRAJBENCH_DEFAULT_EVALUATION=1). There the check still
// fails an error: adding 1e-5 to one entry of every segment's Jacobian
// (d x(t_b) / d x_a, first row and column) or Hessian (in u_a) in
// ../plugins/transcriptions/common/integrator.cpp fails every one of these
// cells (measured when they were chosen). Cells whose
// differences were truncation-dominated (multiple shooting with RK4, and
// compressed Hermite-Simpson, on the Goddard rocket's stiff drag
// exp(-500 (h - 1))) pass at the default since the check extrapolates them
// (core/src/sdk/derivative_check.cpp).
Evaluation EvaluationFor(const Case& c) {
  Evaluation e;
  if (std::getenv("TRAJBENCH_DEFAULT_EVALUATION")) return e;
  const std::string& t = c.variant.transcription;
  const std::string& p = c.problem.name;
  const std::string integrator = OptionOf(c, "integrator");
  const bool substeps = !OptionOf(c, "substeps").empty();
  const bool implicit =
      integrator == "euler-backward" || integrator == "implicit-midpoint";
  // The marionette's fastest spring mode has omega_max = 2 sqrt(k / m) =
  // 200 rad/s; over T = 2 s the default grid's steps are 0.15..0.48 s, h
  // omega_max = 30..96 (10..32 with 3 substeps). Measured there:
  // - RK4 in multiple shooting, and forward Euler with substeps, far
  //   outside their stability intervals (RK4: |h omega| <= 2.83 on the
  //   imaginary axis, 2.78 on the real one; forward Euler amplifies an
  //   undamped mode by sqrt(1 + (h omega)^2) per step) amplify the rounding
  //   of their stages by up to (h omega)^4 / 24 per step: errors of 2.6e-6
  //   (RK4, one step) and 5.2e-6 on entries of 7e-4 (forward Euler, 3
  //   substeps), and with RK4 and 3 substeps Hessian entries of 1e9..7e12
  //   whose differences have the other sign (the measure sees |G_i|, not
  //   the rounding amplified inside the segment); single shooting with RK4
  //   and substeps explodes from every random control (gradients of 1e123,
  //   errors 1e-6..4.5e-6 relative).
  // - The implicit steps of single shooting miss their Newton tolerance
  //   1e-12 (1 + |k|) at perturbed points (evaluation errors while
  //   differencing) or carry the stages' Newton residual into the gradient
  //   (errors 1.5e-6..6.7e-5). Implicit multiple shooting (implicit
  //   midpoint; both implicit methods with 3 substeps): Newton from the
  //   explicit guess k = f(x), off by a factor h omega, lands on another
  //   root at perturbed points (differences of 762 against exact values of
  //   1.7) or misses its tolerance.
  // So these cells run the marionette with duration T = 0.02 s (the
  // problem's parameter; the same springs, masses and costs): steps of
  // 0.0015..0.0048 s, h omega_max <= 0.96 (0.32 with 3 substeps), inside
  // RK4's interval, forward Euler growing by at most 1.16 per segment, the
  // implicit stage equations nearly linear (Newton converges from
  // k = f(x) to the default tolerance). Measured errors: 1.3e-8..6.3e-8 (the
  // largest of three trials per cell).
  // Implicit multiple shooting still fails there: the tolerance 1e-12
  // (and 1e-13, 1e-14) is unattainable at some perturbed points, and with
  // newton_tolerance = 1e-10 every solve converges but the Hessian's
  // differences are off by 1.2e-6..1.7e-6, and by 1.6e-7..3e-7 at a
  // difference step of 1e-5 instead of 1e-6 (at T = 2 s: 2.3e-6, 2e-7 and
  // 2.4e-8 at steps 1e-6, 1e-5 and 1e-4): rounding, amplified by the
  // implicit solves with I - h a J_x (h a k / m = 24 at T = 0.02 s,
  // k / m = 1e4) beyond the eps |F| / h that the check's measure allows
  // for, not a Hessian error (the Jacobians agree to 1e-8). Those cells
  // run with T = 0.005 s: steps of 0.00037..0.0012 s, h omega_max <= 0.24,
  // h a k / m <= 6, errors 1.1e-7..2e-7 at the default tolerance. (Not
  // single shooting and the explicit cells too: there the controls hardly
  // move the chain within 5 ms, and an error of 1e-5 in d x(t_b) / d x_a
  // no longer shows in single shooting's derivatives.)
  if (p == "marionette" &&
      (t == "single-shooting" || t == "multiple-shooting")) {
    const bool stiff_explicit =
        (t == "multiple-shooting" && integrator == "rk4") ||
        (substeps && integrator == "rk4") ||
        (t == "multiple-shooting" && substeps && integrator == "euler-forward");
    const bool stiff_implicit =
        t == "single-shooting"
            ? implicit
            : integrator == "implicit-midpoint" ||
                  (substeps && integrator == "euler-backward");
    if (t == "multiple-shooting" && stiff_implicit) {
      e.problem_parameters = {{"duration", "0.005"}};
    } else if (stiff_explicit || stiff_implicit) {
      e.problem_parameters = {{"duration", "0.02"}};
    }
  }
  // Implicit multiple shooting on the acrobot at the default grid (steps up
  // to 0.48 s; ||df/dx||_2 up to 70 at the random states): Newton's method
  // from k = f(x) converges at the point but fails or lands on another root
  // at some of its perturbations (differences of 1e3..1e5 against exact
  // values of order 1, or an evaluation error while differencing); with
  // backward Euler still in one of three trials at 12 and at 18
  // intervals, never with 3 substeps (steps up to 0.16 s: those cells pass
  // at the default). On 24 intervals (steps up to 0.12 s) every trial
  // passes, with and without substeps (errors below 6e-9).
  if (p == "acrobot-swingup" && t == "multiple-shooting" && implicit &&
      !substeps) {
    e.intervals = 24;
  }
  // Implicit midpoint with 3 substeps on the Goddard rocket: the drag
  // D = Dc v^2 exp(-500 (h - 1)) makes the stage equation of v nearly
  // quadratic in the stage (two roots) and ||df/dx||_2 reach 1.4e5 at the
  // random states of standard deviation 0.3 (median 4, 10% above 1.5e4:
  // v up to 1 at h = 1, the lower bound); Newton then lands on another
  // root at perturbed points (evaluation errors while differencing, errors
  // of 1.6e-6). Nearer the COPS guess (h = 1, v = tau (1 - tau) <= 0.25),
  // at standard deviation 0.1 (||df/dx||_2 up to 2.6e4, 90% below 1.3e3),
  // every trial passes (errors up to 1.5e-7).
  if (p == "goddard-rocket" && t == "multiple-shooting" && substeps &&
      integrator == "implicit-midpoint") {
    e.noise = 0.1;
  }
  return e;
}

TEST_P(TranscriptionConformance, DerivativesMatchCentralDifferences) {
  const Case& c = GetParam();
  const Evaluation e = EvaluationFor(c);
  if (!e.IsDefault()) {
    std::shared_ptr<const Problem> problem = c.problem.problem;
    if (!e.problem_parameters.empty()) {
      problem = host::Registry::Create<Problem>(
          BuildRegistry().Require(PluginKind::kProblem, c.problem.name),
          e.problem_parameters);
    }
    Build(problem, c.variant.options, e.intervals);
    if (HasFatalFailure()) return;
    noise_ = e.noise;
  }
  const NlpDims d = nlp_->dims();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 1.0);
  for (int trial = 0; trial < 3; ++trial) {
    std::vector<double> z = EvaluablePoint(rng), lambda(d.m);
    for (double& v : lambda) v = noise(rng);
    DerivativeCheckReport r =
        CheckNlpDerivatives(*nlp_, z, 0.5 + trial, lambda);
    EXPECT_TRUE(r.ok) << "trial " << trial << ": " << r.Summary();
  }
}

// The rate defect x'(t_j) - f(t_j, x(t_j), u(t_j)) that the harness
// measures at the constraint times, against the NLP's own defect rows:
// one-step rules give D / h (Euler, midpoint) and 2 D / h (trapezoid: the
// quadratic's end slope); separated Hermite-Simpson gives 3 D / (2h) once
// the midpoint rows hold (set here by construction), D the Simpson row.
// Compressed Hermite-Simpson gives 3 D / (2h) at every point: its x_c is the
// cubic's midpoint by construction, and the cubic's slope there is
// 3 (x_b - x_a) / (2h) - (f_a + f_b) / 4, so that
// x'(t_c) - f_c = 3 / (2h) (x_b - x_a - h/6 (f_a + 4 f_c + f_b)); its
// Simpson rows are the first N nx rows, one block per interval.
TEST_P(TranscriptionConformance, TrajectoryDefectIsTheNlpDefect) {
  const Case& c = GetParam();
  const std::string& name = c.variant.transcription;
  double factor = 0;
  std::string rule, form;
  for (const auto& [k, v] : c.variant.options) {
    if (k == "rule") rule = v;
    if (k == "form") form = v;
  }
  const bool separated = name == "hermite-simpson" && form != "compressed";
  if (name == "orthogonal-collocation") {
    std::string scheme = "radau";
    for (const auto& [k, v] : c.variant.options) {
      if (k == "scheme") scheme = v;
    }
    return ExpectCollocatedDefects(scheme == "gauss");
  }
  if (name == "hermite-simpson") {
    factor = 1.5;
  } else if (name == "direct-transcription") {
    factor = rule == "trapezoid" ? 2.0 : 1.0;
  } else {
    GTEST_SKIP() << "no defect relation stated for " << name;
  }
  const ProblemInfo& info = c.problem.problem->info();
  const int nx = info.nx(), nu = info.nu(), w = nx + nu;
  std::mt19937 rng(11);
  std::vector<double> z = RandomPoint(rng);
  if (separated) {
    // Put every midpoint state on the cubic: x_c = (x_a + x_b)/2 + h/8 (f_a -
    // f_b).
    Trajectory tr;
    ASSERT_EQ(nlp_->ToTrajectory(z.data(), &tr), EvalStatus::kOk);
    for (int k = 0; k < grid_.intervals(); ++k) {
      tr.State(0.5 * (tr.t[k] + tr.t[k + 1]), &z[(2 * k + 1) * w]);
    }
  }
  Trajectory tr;
  ASSERT_EQ(nlp_->ToTrajectory(z.data(), &tr), EvalStatus::kOk)
      << nlp_->last_error();
  ASSERT_EQ(tr.Validate(), "");
  ASSERT_EQ(static_cast<int>(tr.constraint_times.size()), grid_.intervals());
  std::vector<double> g(nlp_->dims().m);
  ASSERT_EQ(nlp_->EvalG(z.data(), g.data()), EvalStatus::kOk);
  // Interval j's defect rows lead its stage's rows (the stage view).
  StageView view;
  ASSERT_TRUE(nlp_->Stages(&view));
  std::vector<double> x(nx), xd(nx), u(nu), f(nx);
  for (int j = 0; j < grid_.intervals(); ++j) {
    const double t = tr.constraint_times[j];
    tr.State(t, x.data());
    tr.StateRate(t, xd.data());
    tr.Control(t, u.data());
    ASSERT_EQ(
        c.problem.problem->Dynamics(t, x.data(), u.data(), f.data(), nullptr),
        EvalStatus::kOk);
    const double h = tr.t[j + 1] - tr.t[j];
    for (int i = 0; i < nx; ++i) {
      const double expected = factor * g[view.row_begin[j] + i] / h;
      EXPECT_NEAR(xd[i] - f[i], expected,
                  1e-9 * std::max(1.0, std::abs(expected)))
          << "interval " << j << ", state " << i;
    }
  }
}

// f, grad f, g, the Jacobian and the Hessian at two points in turn (so that
// the shooting methods simulate every time), twice, without one heap
// allocation: every buffer is sized when the NLP is built.
TEST_P(TranscriptionConformance, EvaluationsDoNotAllocate) {
  const NlpDims d = nlp_->dims();
  std::mt19937 rng(5);
  std::vector<double> z1 = EvaluablePoint(rng), z2 = EvaluablePoint(rng);
  std::vector<double> g(d.m), grad(d.n), jac(d.nnz_jac), hess(d.nnz_hess),
      lambda(d.m, 0.3);
  double f;
  auto all = [&](const std::vector<double>& z) {
    nlp_->EvalF(z.data(), &f);
    nlp_->EvalGradF(z.data(), grad.data());
    nlp_->EvalG(z.data(), g.data());
    nlp_->EvalJacobian(z.data(), jac.data());
    if (nlp_->has_hessian())
      nlp_->EvalHessian(z.data(), 1.0, lambda.data(), hess.data());
  };
  const long before = g_allocations.load();
  g_counting = true;
  for (int round = 0; round < 2; ++round) {
    all(z1);
    all(z2);
  }
  g_counting = false;
  EXPECT_EQ(g_allocations.load() - before, 0);
}

std::vector<Case> AllCases() {
  std::vector<Case> out;
  for (const Variant& v : AllVariants()) {
    for (const ProblemCase& p : AllProblems()) out.push_back({v, p});
  }
  return out;
}

INSTANTIATE_TEST_SUITE_P(AllTranscriptions, TranscriptionConformance,
                         ::testing::ValuesIn(AllCases()), [](const auto& info) {
                           std::string n = info.param.variant.Name() + "__" +
                                           info.param.problem.name;
                           for (char& c : n) {
                             if (!std::isalnum(static_cast<unsigned char>(c)))
                               c = '_';
                           }
                           return n;
                         });

}  // namespace
// The stage view reaches a solver plugin through the host's wrapper of
// the NLP (the solver is given the run's timed NLP, not the
// transcription's): the probe solver reports what Nlp::Stages gives it.
// Goddard's rocket at N = 10: one stage per knot and its free final time
// global.
TEST(StageView, ReachesTheSolverThroughTheHost) {
  static const host::Registry* registry = [] {
    auto* r = new host::Registry;
    r->LoadDirectory(TRAJBENCH_PLUGIN_DIR);
    r->LoadDirectory(TRAJBENCH_FAULT_PLUGIN_DIR);
    return r;
  }();
  for (const char* t :
       {"hermite-simpson", "direct-transcription", "multiple-shooting",
        "orthogonal-collocation", "single-shooting"}) {
    host::RunSpec spec;
    spec.problem.name = "goddard-rocket";
    spec.transcription.name = t;
    spec.solver.name = "stage-probe-solver";
    spec.intervals = 10;
    const host::RunResult r = host::RunOne(*registry, spec);
    EXPECT_EQ(r.native_message, std::string(t) == "single-shooting"
                                    ? "no stage view"
                                    : "stage view: 11 stages, 1 global, fits")
        << t;
  }
}

}  // namespace trajbench
