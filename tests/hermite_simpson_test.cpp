// The hermite-simpson transcription: exact sparse derivatives at random
// points, a fixed structure, and solutions with Ipopt against known optima.
#include <algorithm>
#include <cmath>
#include <random>

#include "host/run.h"
#include "test_util.h"
#include "trajbench/derivative_check.h"

namespace trajbench {
namespace {

using testing::BuildRegistry;

struct Transcribed {
  host::Instance<Problem> problem;
  host::Instance<Transcription> transcription;
  std::unique_ptr<TranscribedNlp> nlp;
};

Transcribed Make(const std::string& problem_name, const Grid& grid) {
  const auto& reg = BuildRegistry();
  Transcribed t;
  t.problem = host::Registry::Create<Problem>(
      reg.Require(PluginKind::kProblem, problem_name), {});
  t.transcription = host::Registry::Create<Transcription>(
      reg.Require(PluginKind::kTranscription, "hermite-simpson"), {});
  const ProblemInfo& info = t.problem->info();
  Trajectory guess =
      DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  std::string error;
  t.nlp.reset(t.transcription->Transcribe(*t.problem, grid, guess, &error));
  EXPECT_NE(t.nlp, nullptr) << error;
  return t;
}

// A non-uniform grid: the derivatives must not assume equal steps.
Grid Stretched(int n) {
  Grid g = Grid::Uniform(n);
  for (double& tau : g.tau) tau = tau * tau * (3 - 2 * tau);
  return g;
}

class HermiteSimpsonDerivatives : public ::testing::TestWithParam<std::string> {
};

TEST_P(HermiteSimpsonDerivatives, JacobianAndHessianMatchCentralDifferences) {
  Transcribed t = Make(GetParam(), Stretched(6));
  ASSERT_NE(t.nlp, nullptr);
  const NlpDims d = t.nlp->dims();
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  std::vector<double> z0(d.n), zl(d.n), zu(d.n), gl(d.m), gu(d.m);
  t.nlp->InitialPoint(z0.data());
  t.nlp->Bounds(zl.data(), zu.data(), gl.data(), gu.data());
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<double> z(z0), lambda(d.m);
    // Perturbed points inside the variable bounds, where the solver
    // evaluates (a problem need not be finite outside its bounds).
    for (int i = 0; i < d.n; ++i) {
      z[i] = std::clamp(z[i] + noise(rng), zl[i], zu[i]);
    }
    for (double& v : lambda) v = noise(rng);
    DerivativeCheckReport r =
        CheckNlpDerivatives(*t.nlp, z, 0.5 + trial, lambda);
    EXPECT_TRUE(r.ok) << GetParam() << " trial " << trial << ": "
                      << r.Summary();
    EXPECT_GE(r.entries_checked, d.n + d.m * d.n);
  }
}

TEST_P(HermiteSimpsonDerivatives, StructureIsFixedAndWellFormed) {
  Transcribed t = Make(GetParam(), Grid::Uniform(5));
  ASSERT_NE(t.nlp, nullptr);
  const NlpDims d = t.nlp->dims();
  const ProblemInfo& info = t.problem->info();
  const int w = info.nx() + info.nu();
  EXPECT_EQ(d.n, (2 * 5 + 1) * w + (info.free_final_time ? 1 : 0));
  EXPECT_EQ(d.m, 2 * 5 * info.nx() + (2 * 5 + 1) * info.num_path);
  std::vector<int> r1(d.nnz_jac), c1(d.nnz_jac), r2(d.nnz_jac), c2(d.nnz_jac);
  t.nlp->JacobianStructure(r1.data(), c1.data());
  std::vector<double> z(d.n), v(d.nnz_jac);
  t.nlp->InitialPoint(z.data());
  ASSERT_EQ(t.nlp->EvalJacobian(z.data(), v.data()), EvalStatus::kOk);
  t.nlp->JacobianStructure(r2.data(), c2.data());
  EXPECT_EQ(r1, r2);
  EXPECT_EQ(c1, c2);
  for (int k = 0; k < d.nnz_jac; ++k) {
    ASSERT_TRUE(r1[k] >= 0 && r1[k] < d.m && c1[k] >= 0 && c1[k] < d.n) << k;
  }
  std::vector<int> hr(d.nnz_hess), hc(d.nnz_hess);
  t.nlp->HessianStructure(hr.data(), hc.data());
  for (int k = 0; k < d.nnz_hess; ++k) {
    ASSERT_TRUE(hr[k] >= hc[k] && hr[k] < d.n && hc[k] >= 0) << k;
  }
}

INSTANTIATE_TEST_SUITE_P(AllProblems, HermiteSimpsonDerivatives,
                         ::testing::ValuesIn(testing::ProblemNames()),
                         [](const auto& info) {
                           std::string n = info.param;
                           for (char& c : n) {
                             if (c == '-') c = '_';
                           }
                           return n;
                         });

host::RunResult Solve(const std::string& problem, int intervals) {
  host::RunSpec spec;
  spec.problem = problem;
  spec.transcription = "hermite-simpson";
  spec.solver = "ipopt";
  spec.intervals = intervals;
  return host::RunOne(BuildRegistry(), spec);
}

// Hermite-Simpson is exact on the double integrator at any N: the optimal
// states are cubic and u^2 is quadratic (problems.md D1).
TEST(HermiteSimpsonSolve, DoubleIntegratorReachesTheAnalyticOptimum) {
  host::RunResult r = Solve("double-integrator", 10);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.native_message << r.error;
  EXPECT_NEAR(r.objective, 12.0, 1e-8);
  EXPECT_NEAR(r.metrics.objective_true, 12.0, 1e-8);
  EXPECT_TRUE(r.metrics.feasible);
  // u(t) = 6 - 12 t on a dense grid, through the method's interpolant.
  double worst = 0;
  for (int i = 0; i <= 1000; ++i) {
    const double t = i / 1000.0;
    double u;
    r.trajectory.Control(t, &u);
    worst = std::max(worst, std::abs(u - (6 - 12 * t)));
  }
  EXPECT_LT(worst, 1e-6);
  EXPECT_LT(r.metrics.control_error, 1e-6);
  EXPECT_LT(r.metrics.state_error, 1e-6);
}

// problems.md section 12: 58.807666 at N = 100 from the straight-line guess.
TEST(HermiteSimpsonSolve, CartpoleFromTheStraightLine) {
  host::RunResult r = Solve("cartpole", 100);
  ASSERT_EQ(r.status, SolveStatus::kSolved) << r.native_message << r.error;
  EXPECT_NEAR(r.objective, 58.8077, 1e-3);
  EXPECT_LT(r.metrics.defect_max, 1e-7);
  // Between the collocation points the cubic does not satisfy the dynamics
  // exactly: the dense defect is a discretization error, reported, not zero.
  EXPECT_GT(r.metrics.dense_defect_max, 1e-6);
  EXPECT_TRUE(std::isfinite(r.metrics.dense_defect_max));
  EXPECT_TRUE(r.metrics.feasible);
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.evaluations.hess, 0);
}

}  // namespace
}  // namespace trajbench
