// fddp and its model (plugins/solvers/ddp/ddp_model.h): on a
// linear-quadratic problem the step of the backward pass is the Newton
// step of the KKT system that the interior point's block elimination
// (BlockKkt) solves, and its costate that system's multipliers; on
// multiple shooting's NLPs the reduced gradient of the costate is the
// gradient of the objective along the dynamics (central differences); and
// the plugin reaches ipopt's objective on the same cells.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "block_kkt.h"
#include "ddp_model.h"
#include "host/run.h"
#include "test_util.h"
#include "trajbench/problem.h"
#include "trajbench/transcription.h"

namespace trajbench {
namespace {

using solvers::BlockKkt;
using solvers::DdpModel;

// x_{k+1} = A x_k + B u_k + C u_{k+1} + E p, k = 0 .. N-1, stage k =
// (x_k, u_k), a global p; a convex quadratic cost with couplings between
// stage k's state and u_{k+1} and with p. Random data, gaps open.
struct LqProblem {
  static constexpr int nx = 2, nu = 1, w = nx + nu, N = 6;
  int n = (N + 1) * w + 1, m = N * nx, p = (N + 1) * w;
  StageView view;
  std::vector<int> jr, jc, hr, hc;
  std::vector<double> jv, hv, grad, g;

  explicit LqProblem(unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    // N + 1 stages; the last has no rows; p after them.
    for (int k = 0; k <= N + 1; ++k) {
      view.var_begin.push_back(k * w);
      view.row_begin.push_back(std::min(k, N) * nx);
    }
    view.num_states = nx;
    for (int k = 0; k < N; ++k) view.dynamics_row.push_back(k * nx);
    auto jac = [&](int r, int c, double v) {
      jr.push_back(r);
      jc.push_back(c);
      jv.push_back(v);
    };
    for (int k = 0; k < N; ++k) {
      for (int i = 0; i < nx; ++i) {
        const int r = k * nx + i;
        for (int j = 0; j < w; ++j) jac(r, k * w + j, u(rng));
        jac(r, (k + 1) * w + i, 1.0);
        jac(r, (k + 1) * w + nx, u(rng));
        jac(r, p, 0.3 * u(rng));
      }
    }
    auto hess = [&](int r, int c, double v) {
      hr.push_back(std::max(r, c));
      hc.push_back(std::min(r, c));
      hv.push_back(v);
    };
    for (int k = 0; k <= N; ++k) {
      for (int a = 0; a < w; ++a) {
        hess(k * w + a, k * w + a, 2.0 + u(rng));
        for (int b = 0; b < a; ++b) hess(k * w + a, k * w + b, 0.3 * u(rng));
      }
      if (k < N) hess((k + 1) * w + nx, k * w, 0.2 * u(rng));
      hess(p, k * w, 0.1 * u(rng));
    }
    hess(p, p, 3.0);
    for (int j = 0; j < n; ++j) grad.push_back(u(rng));
    for (int r = 0; r < m; ++r) g.push_back(0.5 * u(rng));
  }

  NlpDims dims() const {
    return {n, m, static_cast<int>(jr.size()), static_cast<int>(hr.size())};
  }
};

// The Newton step of min grad^T dz + 1/2 dz^T H dz s.t. g + J dz = 0 and
// the multipliers y (L = phi + y^T g), by BlockKkt.
void KktStep(const LqProblem& lq, std::vector<double>* dz,
             std::vector<double>* y) {
  BlockKkt kkt(lq.view, lq.dims(), lq.jr.data(), lq.jc.data(), lq.hr.data(),
               lq.hc.data());
  std::vector<double> d_w(lq.n, 0.0), d_c(lq.m, 0.0);
  kkt.Factorize(lq.jv.data(), lq.hv.data(), d_w.data(), d_c.data());
  std::vector<double> r(lq.n + lq.m);
  for (int j = 0; j < lq.n; ++j) r[j] = -lq.grad[j];
  for (int i = 0; i < lq.m; ++i) r[lq.n + i] = -lq.g[i];
  kkt.Solve(r.data());
  dz->assign(r.begin(), r.begin() + lq.n);
  y->assign(r.begin() + lq.n, r.end());
}

TEST(DdpModel, BackwardPassGivesTheKktStepOnALinearQuadraticProblem) {
  for (unsigned seed : {1u, 2u, 3u}) {
    const LqProblem lq(seed);
    DdpModel model(lq.view, lq.dims(), lq.jr.data(), lq.jc.data(),
                   static_cast<int>(lq.hr.size()), lq.hr.data(), lq.hc.data());
    model.Load(lq.grad.data(), lq.hv.data(), lq.jv.data(), lq.g.data());
    const std::vector<double> z(lq.n, 0.0);
    const std::vector<double> lo(lq.n, -INFINITY), hi(lq.n, INFINITY);
    ASSERT_TRUE(model.Backward(0.0, z.data(), lo.data(), hi.data()));
    Eigen::VectorXd dz;
    model.LinearStep(&dz);
    std::vector<double> kkt_dz, y;
    KktStep(lq, &kkt_dz, &y);
    for (int j = 0; j < lq.n; ++j) {
      EXPECT_NEAR(dz[j], kkt_dz[j], 1e-12 * std::max(1.0, std::abs(dz[j])))
          << "seed " << seed << ", variable " << j;
    }
    // At z + dz (g = 0 there, the gradient grad + H dz), the costate is
    // the KKT system's multipliers and the reduced gradient vanishes.
    std::vector<double> grad1 = lq.grad, g1(lq.m, 0.0);
    for (size_t e = 0; e < lq.hr.size(); ++e) {
      grad1[lq.hr[e]] += lq.hv[e] * dz[lq.hc[e]];
      if (lq.hr[e] != lq.hc[e]) grad1[lq.hc[e]] += lq.hv[e] * dz[lq.hr[e]];
    }
    model.Load(grad1.data(), lq.hv.data(), lq.jv.data(), g1.data());
    Eigen::VectorXd lambda, reduced;
    model.Costate(&lambda, &reduced);
    for (int i = 0; i < lq.m; ++i) {
      EXPECT_NEAR(lambda[i], y[i], 1e-11 * std::max(1.0, std::abs(y[i])))
          << "seed " << seed << ", row " << i;
    }
    EXPECT_LT(reduced.lpNorm<Eigen::Infinity>(), 1e-11) << "seed " << seed;
    EXPECT_EQ(model.MaxGap(), 0.0);
  }
}

// A Hessian entry between stage k and stage k+1's state has no place in a
// stage cost: refused, naming it.
TEST(DdpModel, RefusesACouplingWithTheNextState) {
  LqProblem lq(4);
  lq.hr.push_back(LqProblem::w);  // x_1's first state with x_0's.
  lq.hc.push_back(0);
  try {
    DdpModel model(lq.view, lq.dims(), lq.jr.data(), lq.jc.data(),
                   static_cast<int>(lq.hr.size()), lq.hr.data(), lq.hc.data());
    ADD_FAILURE() << "the coupling was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("with the state of stage 1"),
              std::string::npos)
        << e.what();
  }
}

// The box QP of Box-DDP against the minimizer found by enumerating the
// active sets of a 3-variable problem.
TEST(DdpModel, BoxQpFindsTheBoxedMinimizer) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Matrix3d r;
    for (int a = 0; a < 9; ++a) r.data()[a] = u(rng);
    const Eigen::MatrixXd h =
        r * r.transpose() + 0.5 * Eigen::Matrix3d::Identity();
    const Eigen::VectorXd q = 3 * Eigen::Vector3d(u(rng), u(rng), u(rng));
    const Eigen::VectorXd lo = -Eigen::Vector3d::Constant(0.5);
    const Eigen::VectorXd hi = Eigen::Vector3d::Constant(0.7);
    Eigen::VectorXd x = Eigen::Vector3d::Zero();
    std::vector<char> free;
    Eigen::LLT<Eigen::MatrixXd> llt;
    ASSERT_TRUE(solvers::BoxQp(h, q, lo, hi, &x, &free, &llt));
    // KKT of the box QP: the gradient is zero on the free variables and
    // points outward on the clamped ones.
    const Eigen::VectorXd grad = q + h * x;
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(x[i], lo[i]);
      EXPECT_LE(x[i], hi[i]);
      if (x[i] > lo[i] && x[i] < hi[i]) {
        EXPECT_NEAR(grad[i], 0.0, 1e-10) << "trial " << trial;
      } else if (x[i] == lo[i]) {
        EXPECT_GE(grad[i], -1e-10) << "trial " << trial;
      } else {
        EXPECT_LE(grad[i], 1e-10) << "trial " << trial;
      }
    }
  }
}

// On multiple shooting's NLP, at a point where the dynamics hold, the
// costate's reduced gradient on a control (or the free final time) is the
// derivative of phi along the rollout that keeps the dynamics: central
// differences with the states rolled out again by EvalDynamics. phi = f +
// state_weight/2 sum_k ||x_k||^2 (an objective on the controls or t_f
// alone would leave the costate zero).
void ExpectReducedGradientAlongTheDynamics(const std::string& problem_name,
                                           double state_weight) {
  const testing::Transcribed cell =
      testing::Transcribe(problem_name, "multiple-shooting", {}, 8);
  ASSERT_NE(cell.nlp, nullptr) << cell.error;
  TranscribedNlp* nlp = cell.nlp.get();
  StageView view;
  ASSERT_TRUE(nlp->Stages(&view));
  ASSERT_TRUE(view.has_dynamics());
  const NlpDims d = nlp->dims();
  std::vector<int> jr(d.nnz_jac), jc(d.nnz_jac), hr(d.nnz_hess), hc(d.nnz_hess);
  nlp->JacobianStructure(jr.data(), jc.data());
  nlp->HessianStructure(hr.data(), hc.data());
  DdpModel model(view, d, jr.data(), jc.data(), d.nnz_hess, hr.data(),
                 hc.data());
  const int S = view.num_stages(), nx = view.num_states;
  auto rollout = [&](std::vector<double>* z) {
    std::vector<double> x(nx);
    for (int k = 0; k + 1 < S; ++k) {
      ASSERT_EQ(nlp->EvalDynamics(k, z->data(), x.data()), EvalStatus::kOk)
          << nlp->last_error();
      std::copy(x.begin(), x.end(), z->begin() + view.var_begin[k + 1]);
    }
  };
  std::vector<double> z(d.n);
  nlp->InitialPoint(z.data());
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.01);
  for (int j = 0; j < d.n; ++j) {
    z[j] += noise(rng) * (j >= view.var_begin[S] ? 0.1 : 1.0);
  }
  rollout(&z);
  std::vector<char> is_state(d.n, 0);
  for (int k = 1; k < S; ++k) {
    for (int i = 0; i < nx; ++i) is_state[view.var_begin[k] + i] = 1;
  }
  auto phi = [&](const std::vector<double>& at) {
    double f = 0.0;
    EXPECT_EQ(nlp->EvalF(at.data(), &f), EvalStatus::kOk);
    for (int j = 0; j < d.n; ++j) {
      if (is_state[j]) f += 0.5 * state_weight * at[j] * at[j];
    }
    return f;
  };
  std::vector<double> grad(d.n), g(d.m), jac(d.nnz_jac);
  ASSERT_EQ(nlp->EvalGradF(z.data(), grad.data()), EvalStatus::kOk);
  for (int j = 0; j < d.n; ++j) {
    if (is_state[j]) grad[j] += state_weight * z[j];
  }
  ASSERT_EQ(nlp->EvalG(z.data(), g.data()), EvalStatus::kOk);
  ASSERT_EQ(nlp->EvalJacobian(z.data(), jac.data()), EvalStatus::kOk);
  model.Load(grad.data(), nullptr, jac.data(), g.data());
  EXPECT_LT(model.MaxGap(), 1e-12);
  Eigen::VectorXd lambda, reduced;
  model.Costate(&lambda, &reduced);
  auto f_along = [&](int j, double h) {
    std::vector<double> zp = z;
    zp[j] += h;
    rollout(&zp);
    return phi(zp);
  };
  int checked = 0;
  for (int j = 0; j < d.n; ++j) {
    if (is_state[j]) {
      EXPECT_NEAR(reduced[j], 0.0, 1e-10) << "state variable " << j;
      continue;
    }
    const double h = 1e-6 * std::max(1.0, std::abs(z[j]));
    const double fd = (f_along(j, h) - f_along(j, -h)) / (2 * h);
    EXPECT_NEAR(reduced[j], fd, 1e-6 * std::max(1.0, std::abs(fd)))
        << problem_name << ", variable " << j;
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

TEST(DdpModel, ReducedGradientIsTheGradientAlongTheDynamics) {
  // Van der Pol's own Lagrange cost on the states; brachistochrone's free
  // final time, its objective t_f with a term on the states added.
  ExpectReducedGradientAlongTheDynamics("van-der-pol", 0.0);
  ExpectReducedGradientAlongTheDynamics("brachistochrone", 1.0);
}

struct Cell {
  std::string problem;
  int intervals;
  std::string hessian;
};

class Fddp : public ::testing::TestWithParam<Cell> {};

host::RunResult RunCellWith(const Cell& c, const std::string& solver) {
  host::RunSpec spec;
  spec.problem.name = c.problem;
  spec.transcription.name = "multiple-shooting";
  spec.solver.name = solver;
  if (solver == "fddp") spec.solver.options = {{"hessian", c.hessian}};
  spec.intervals = c.intervals;
  return host::RunOne(testing::BuildRegistry(), spec);
}

TEST_P(Fddp, ReachesIpoptsObjectiveOnMultipleShooting) {
  const host::RunResult ipopt = RunCellWith(GetParam(), "ipopt");
  const host::RunResult ours = RunCellWith(GetParam(), "fddp");
  ASSERT_EQ(ipopt.status, SolveStatus::kSolved) << ipopt.native_message;
  EXPECT_EQ(ours.status, SolveStatus::kSolved) << ours.native_message;
  EXPECT_NEAR(ours.objective, ipopt.objective,
              1e-6 * std::max(1.0, std::abs(ipopt.objective)));
  EXPECT_GT(ours.evaluations.dynamics, 0);
  // Certified by the harness with the multipliers fddp returns.
  EXPECT_EQ(ours.kkt.multipliers, "solver");
  EXPECT_TRUE(ours.certified)
      << "stationarity " << ours.kkt.stationarity << ", complementarity "
      << ours.kkt.complementarity;
}

// A terminal equality through the augmented Lagrangian (cartpole), a free
// final time at its bound (pendulum-swingup), control bounds active
// (arm-toss), no row but the dynamics (lqr-scalar, van-der-pol: the
// augmented Lagrangian evaluates no g), a time-optimal problem
// (brachistochrone), both Hessians.
INSTANTIATE_TEST_SUITE_P(
    Cells, Fddp,
    ::testing::Values(Cell{"cartpole", 30, "exact"},
                      Cell{"pendulum-swingup", 30, "gauss-newton"},
                      Cell{"pendulum-swingup", 30, "exact"},
                      Cell{"arm-toss", 30, "gauss-newton"},
                      Cell{"lqr-scalar", 20, "exact"},
                      Cell{"van-der-pol", 40, "gauss-newton"},
                      Cell{"brachistochrone", 20, "exact"}),
    [](const ::testing::TestParamInfo<Cell>& info) {
      std::string s = info.param.problem + "_" + info.param.hessian;
      for (char& c : s) {
        if (c == '-') c = '_';
      }
      return s;
    });

// A linear-quadratic problem without other rows is one DDP step: its
// model is exact (RK4 keeps the dynamics linear and the cost quadratic).
TEST(FddpSolves, LinearQuadraticInOneIteration) {
  const host::RunResult r =
      RunCellWith({"lqr-scalar", 20, "gauss-newton"}, "fddp");
  EXPECT_EQ(r.status, SolveStatus::kSolved) << r.native_message;
  EXPECT_EQ(r.iterations, 1);
}

// An NLP without explicit dynamics is skipped with the reason.
TEST(FddpSkips, CollocationHasNoExplicitDynamics) {
  host::RunSpec spec;
  spec.problem.name = "pendulum-swingup";
  spec.transcription.name = "hermite-simpson";
  spec.solver.name = "fddp";
  spec.intervals = 10;
  const host::RunResult r = host::RunOne(testing::BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSkipped);
  EXPECT_NE(r.native_message.find("no explicit dynamics"), std::string::npos)
      << r.native_message;
}

}  // namespace
}  // namespace trajbench
