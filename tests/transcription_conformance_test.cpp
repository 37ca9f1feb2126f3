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

#include "test_util.h"
#include "trajbench/derivative_check.h"

// Every heap allocation of the process goes through malloc (operator new,
// Eigen's aligned_malloc), here counted while g_counting is set: the NLP
// contract (nlp.h) is that evaluations allocate nothing. glibc's own entry
// point does the work.
extern "C" void* __libc_malloc(std::size_t);
static std::atomic<long> g_allocations{0};
static std::atomic<bool> g_counting{false};
extern "C" void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) ++g_allocations;
  return __libc_malloc(n);
}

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

class TranscriptionConformance : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    const Case& c = GetParam();
    transcription_ = host::Registry::Create<Transcription>(
        BuildRegistry().Require(PluginKind::kTranscription,
                                c.variant.transcription),
        c.variant.options);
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
    grid_ = Stretched(6);
    Trajectory guess =
        DefaultGuess(info, grid_.Times(info.initial_time, info.final_time));
    std::string error;
    nlp_.reset(
        transcription_->Transcribe(*c.problem.problem, grid_, guess, &error));
    ASSERT_NE(nlp_, nullptr) << error;
  }

  // A random point near the initial point (t_f, if free, stays positive).
  std::vector<double> RandomPoint(std::mt19937& rng) const {
    const NlpDims d = nlp_->dims();
    std::vector<double> z(d.n);
    nlp_->InitialPoint(z.data());
    std::normal_distribution<double> noise(0.0, 0.3);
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

  host::Instance<Transcription> transcription_;
  Grid grid_;
  std::unique_ptr<TranscribedNlp> nlp_;
};

TEST_P(TranscriptionConformance, StructureIsFixedAndWellFormed) {
  const NlpDims d = nlp_->dims();
  ASSERT_GT(d.n, 0);
  std::vector<int> r1(d.nnz_jac), c1(d.nnz_jac), r2(d.nnz_jac), c2(d.nnz_jac);
  nlp_->JacobianStructure(r1.data(), c1.data());
  std::mt19937 rng(3);
  std::vector<double> z = EvaluablePoint(rng), v(d.nnz_jac), g(d.m);
  ASSERT_EQ(nlp_->EvalJacobian(z.data(), v.data()), EvalStatus::kOk)
      << nlp_->last_error();
  ASSERT_EQ(nlp_->EvalG(z.data(), g.data()), EvalStatus::kOk);
  nlp_->JacobianStructure(r2.data(), c2.data());
  EXPECT_EQ(r1, r2);
  EXPECT_EQ(c1, c2);
  for (int k = 0; k < d.nnz_jac; ++k) {
    ASSERT_TRUE(r1[k] >= 0 && r1[k] < d.m && c1[k] >= 0 && c1[k] < d.n) << k;
  }
  if (nlp_->has_hessian()) {
    std::vector<int> hr(d.nnz_hess), hc(d.nnz_hess);
    nlp_->HessianStructure(hr.data(), hc.data());
    for (int k = 0; k < d.nnz_hess; ++k) {
      ASSERT_TRUE(hr[k] >= hc[k] && hr[k] < d.n && hc[k] >= 0) << k;
    }
  }
  std::vector<double> zl(d.n), zu(d.n), gl(d.m), gu(d.m);
  nlp_->Bounds(zl.data(), zu.data(), gl.data(), gu.data());
  for (int i = 0; i < d.n; ++i) EXPECT_LE(zl[i], zu[i]) << i;
  for (int i = 0; i < d.m; ++i) EXPECT_LE(gl[i], gu[i]) << i;
}

// Cells whose central differences are unusable at random points, found
// when the problem library grew (branch problems); the transcriptions'
// owners decide. Cells whose differences were truncation-dominated
// (multiple shooting with RK4, and compressed Hermite-Simpson, on the
// Goddard rocket's stiff drag exp(-500 (h - 1)); three substeps on the
// rocket and the acrobot) pass since the check extrapolates a difference
// whose truncation error visibly exceeds its rounding
// (core/src/sdk/derivative_check.cpp). Implicit multiple shooting on the
// acrobot: at random states the Newton solve of a step fails, or
// converges elsewhere, at the perturbed points (differences of 1e5..1e6
// against exact values of order 1); the same for implicit midpoint with
// three substeps on the rocket.
// For the implicit acrobot cells, tried (branch shoot): halving the
// Newton step until ||r||_inf decreases passes these cells, but backward
// Euler on the Goddard rocket then stalls within newton_max_iterations;
// Deuflhard's natural monotonicity test keeps the rocket and fails the
// acrobot again.
// The marionette (branch mari), whose fastest spring mode has omega_max =
// 2 sqrt(k / m) = 200 rad/s, on this 6-interval grid of T = 2 s (steps
// 0.06..0.5 s, h omega_max = 12..100): multiple shooting with RK4 is far
// outside RK4's stability interval (h omega <= 2.8), each segment
// amplifies the rounding of its stages by (h omega)^4 / 24 and the
// differences of O(1e4) entries carry errors of 1e-6..4e-6 relative (the
// scale-aware measure sees |G_i|, not the rounding amplified inside the
// segment); with implicit midpoint, Newton's method from the explicit
// guess k = f(x) (off by a factor h omega) converges to another root at
// perturbed points (differences of 762 against exact values of 1.7);
// single shooting with backward Euler fails an evaluation while
// differencing: the default Newton tolerance 1e-12 (1 + |k|) is below the
// attainable residual, about cond(I - h J) eps |f| with cond up to h 4k/m
// = 2e4 here (with newton_tolerance 1e-9 both of its cells pass).
std::string KnownUnusableDifferences(const Case& c) {
  // TRAJBENCH_NO_SKIPS=1 runs every cell: to re-measure the causes below.
  if (std::getenv("TRAJBENCH_NO_SKIPS")) return "";
  const std::string& t = c.variant.transcription;
  const std::string& p = c.problem.name;
  std::string integrator;
  for (const auto& [k, v] : c.variant.options) {
    if (k == "integrator") integrator = v;
  }
  if (p == "marionette") {
    bool substeps = false;
    for (const auto& [k, v] : c.variant.options) substeps |= k == "substeps";
    if (t == "multiple-shooting" && integrator == "rk4") {
      return "rounding error of RK4 far outside its stability interval";
    }
    // With 3 substeps (h omega_max = 4..33): single shooting with RK4
    // explodes from every random control (gradients of 1e132, no moderate
    // point in 50 draws); multiple shooting amplifies the rounding of
    // forward Euler (errors 4e-6 on entries of 7e-4) and misses backward
    // Euler's Newton tolerance as above.
    if (substeps &&
        ((t == "single-shooting" && integrator == "rk4") ||
         (t == "multiple-shooting" &&
          (integrator == "euler-forward" || integrator == "euler-backward")))) {
      return "explicit steps beyond their stability limit, or implicit steps "
             "missing their Newton tolerance, with substeps";
    }
    // Single shooting with implicit midpoint (with main's exact shooting
    // Hessians): the differenced gradients carry the Newton stages'
    // residual, not rounding alone: at one entry the difference is off by
    // 1.9e-5 at newton_tolerance 1e-12 and 3.7e-5 at 1e-10, while the exact
    // value stays at -1.95121657176; 1e-14 is unattainable.
    if ((t == "multiple-shooting" && integrator == "implicit-midpoint") ||
        (t == "single-shooting" && integrator == "euler-backward") ||
        (t == "single-shooting" && integrator == "implicit-midpoint")) {
      return "Newton solves of implicit steps at h omega_max = 12..100 jump "
             "to another root or miss their 1e-12 tolerance";
    }
  }
  if (t == "multiple-shooting" && p == "acrobot-swingup" &&
      (integrator == "euler-backward" || integrator == "implicit-midpoint")) {
    return "Newton solves of implicit steps fail or jump at random states";
  }
  bool substeps = false;
  for (const auto& [k, v] : c.variant.options) substeps |= k == "substeps";
  if (substeps && t == "multiple-shooting" && p == "goddard-rocket" &&
      integrator == "implicit-midpoint") {
    return "Newton solves of implicit steps fail or jump at random states";
  }
  return "";
}

TEST_P(TranscriptionConformance, DerivativesMatchCentralDifferences) {
  const std::string known = KnownUnusableDifferences(GetParam());
  if (!known.empty()) GTEST_SKIP() << known;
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
  int blocks_per_interval = 1;
  std::string rule, form;
  for (const auto& [k, v] : c.variant.options) {
    if (k == "rule") rule = v;
    if (k == "form") form = v;
  }
  const bool separated = name == "hermite-simpson" && form != "compressed";
  if (name == "hermite-simpson") {
    factor = 1.5;
    blocks_per_interval = separated ? 2 : 1;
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
      const double expected = factor * g[j * blocks_per_interval * nx + i] / h;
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
}  // namespace trajbench
