// The harness's metrics on trajectories whose figures are known.
#include "host/metrics.h"

#include <gtest/gtest.h>

#include <cmath>

#include "problems/double_integrator.h"
#include "trajbench/problem_model.h"

namespace trajbench::host {
namespace {

using problems::DoubleIntegrator;

OcpProblem<DoubleIntegrator> MakeDoubleIntegrator() {
  return OcpProblem<DoubleIntegrator>(
      Options::Resolve(DoubleIntegrator::Meta().options, {}, false));
}

// The analytic optimum sampled on knots with the cubic Hermite interpolant,
// which represents it exactly (its states are cubic).
Trajectory Analytic(const Problem& p, int n) {
  Trajectory tr;
  tr.nx = 2;
  tr.nu = 1;
  tr.state_interpolation = StateInterpolation::kCubicHermite;
  tr.control_interpolation = ControlInterpolation::kLinear;
  for (int k = 0; k <= n; ++k) {
    double t = static_cast<double>(k) / n, x[2], u[1], f[2];
    p.AnalyticSolution(t, x, u);
    p.Dynamics(t, x, u, f, nullptr);
    tr.t.push_back(t);
    tr.x.insert(tr.x.end(), x, x + 2);
    tr.u.push_back(u[0]);
    tr.xdot.insert(tr.xdot.end(), f, f + 2);
    if (k < n) tr.constraint_times.push_back(t + 0.5 / n);
  }
  return tr;
}

TEST(Metrics, AnalyticOptimumHasZeroErrors) {
  auto p = MakeDoubleIntegrator();
  Metrics m = ComputeMetrics(p, Analytic(p, 7));
  EXPECT_EQ(m.error, "");
  EXPECT_NEAR(m.objective_true, 12.0, 1e-12);
  EXPECT_NEAR(m.objective_gap, 0.0, 1e-12);
  EXPECT_LT(m.defect_max, 1e-12);
  EXPECT_LT(m.dense_defect_max, 1e-12);
  EXPECT_LT(m.collocation_error, 1e-12);
  EXPECT_LT(m.resim_error, 1e-9);
  EXPECT_LT(m.state_error, 1e-12);
  EXPECT_LT(m.control_error, 1e-12);
  EXPECT_EQ(m.boundary_violation, 0.0);
  EXPECT_TRUE(m.feasible);
}

TEST(Metrics, APerturbedTrajectoryShowsItsDefectAndBoundaryError) {
  auto p = MakeDoubleIntegrator();
  Trajectory tr = Analytic(p, 7);
  tr.x[2 * 7] += 1e-3;  // x at the final knot.
  Metrics m = ComputeMetrics(p, tr);
  EXPECT_NEAR(m.boundary_violation, 1e-3, 1e-12);
  EXPECT_GT(m.defect_max, 1e-3);
  EXPECT_GT(m.dense_defect_max, 1e-3);
  EXPECT_FALSE(m.feasible);
  // The open-loop controls still drive x_sim to the true target.
  EXPECT_NEAR(m.resim_error, 1e-3, 1e-8);
  EXPECT_LT(m.resim_final_error, 1e-9);
}

// A model whose dynamics are NaN for x < 0: sqrt(x).
struct SqrtModel {
  static constexpr int kStates = 1;
  static constexpr int kControls = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "sqrt";
    return m;
  }
  explicit SqrtModel(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"x"};
    i.control_names = {"u"};
    i.x_lower = i.u_lower = i.x0_lower = i.xf_lower = {-kInfinity};
    i.x_upper = i.u_upper = i.x0_upper = i.xf_upper = {kInfinity};
    return i;
  }
  template <class S>
  Vec<S, 1> Dynamics(const S&, const Vec<S, 1>& x, const Vec<S, 1>& u) const {
    using std::sqrt;
    return Vec<S, 1>(sqrt(x(0)) + u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 1>&, const Vec<S, 1>& u) const {
    return u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 1>&) const {
    return S(0.0);
  }
};

TEST(Metrics, NanFromTheDynamicsIsAnErrorThatNamesTheFunction) {
  OcpProblem<SqrtModel> p(Options{});
  Trajectory tr;
  tr.nx = tr.nu = 1;
  tr.t = {0, 1};
  tr.x = {1, -1};
  tr.u = {0, 0};
  Metrics m = ComputeMetrics(p, tr);
  EXPECT_EQ(
      m.error.rfind("evaluating the trajectory: dynamics of 'sqrt' is not "
                    "finite at t = ",
                    0),
      0u)
      << m.error;
  EXPECT_FALSE(m.feasible);
}

// A shooting trajectory (no constraint times) is judged by its continuity:
// an open joint of 1e-2 in the middle fails "dynamics" by the continuity gap,
// which measures the jump itself (the drift before and after is nil: the
// knots are the analytic optimum, whose interpolant is exact).
TEST(Metrics, AShootingTrajectoryWithAnOpenJointIsInfeasible) {
  auto p = MakeDoubleIntegrator();
  Trajectory tr = Analytic(p, 8);
  tr.constraint_times.clear();
  Metrics closed = ComputeMetrics(p, tr);
  EXPECT_LT(closed.continuity_gap, 1e-9);
  EXPECT_TRUE(closed.feasible) << closed.error;
  // Knot 4 moved: a jump between segment 3's end and segment 4's start.
  tr.x[2 * 4] += 1e-2;
  Metrics open = ComputeMetrics(p, tr);
  EXPECT_NEAR(open.continuity_gap, 1e-2, 1e-8);
  EXPECT_FALSE(open.feasible);
  ASSERT_FALSE(open.infeasible.empty());
  EXPECT_EQ(open.infeasible.front(), "dynamics");
  // With the method's constraint times, the same trajectory is judged by its
  // defects there instead (which the moved knot also breaks).
  tr.constraint_times = Analytic(p, 8).constraint_times;
  EXPECT_GT(ComputeMetrics(p, tr).defect_max, 1e-3);
}

// A figure that could not be computed never passes: an invalid trajectory
// fails every part.
TEST(Metrics, ANullMeasureFailsItsPart) {
  auto p = MakeDoubleIntegrator();
  Trajectory tr = Analytic(p, 4);
  tr.x.pop_back();
  Metrics m = ComputeMetrics(p, tr);
  EXPECT_FALSE(m.feasible);
  EXPECT_EQ(m.infeasible.size(), std::size(kFeasibilityParts));
}

// The gap to the reference is relative, |J_ref| floored only near zero.
TEST(Metrics, TheObjectiveGapIsRelative) {
  auto p = MakeDoubleIntegrator();  // J_ref = 12.
  Trajectory tr = Analytic(p, 7);
  for (double& u : tr.u) u *= 1.01;
  Metrics m = ComputeMetrics(p, tr);
  EXPECT_NEAR(m.objective_gap, (m.objective_true - 12.0) / 12.0, 1e-15);
}

}  // namespace
}  // namespace trajbench::host
