// Solutions of the hermite-simpson transcription with Ipopt against known
// optima (its derivatives are in transcription_conformance_test.cpp).
#include <cmath>

#include "host/run.h"
#include "test_util.h"

namespace trajbench {
namespace {

using testing::BuildRegistry;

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
