// The KKT factorization through the stage view (block_kkt.h): Bunch and
// Kaufman's dense LDL^T against Eigen's solves and eigenvalues, and the
// block elimination against the dense KKT matrix of real NLPs, solution
// and inertia.
#include "block_kkt.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "host/loader.h"
#include "test_util.h"
#include "trajbench/transcription.h"

namespace trajbench::solvers {
namespace {

using host::Registry;

Inertia EigenInertia(const Eigen::MatrixXd& a, double zero) {
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(a);
  Inertia i;
  for (double v : eig.eigenvalues()) {
    if (std::abs(v) <= zero) {
      ++i.zero;
    } else {
      ++(v > 0 ? i.positive : i.negative);
    }
  }
  return i;
}

void ExpectInertia(const Inertia& got, const Inertia& want) {
  EXPECT_EQ(got.positive, want.positive);
  EXPECT_EQ(got.negative, want.negative);
  EXPECT_EQ(got.zero, want.zero);
}

TEST(DenseLdlt, SolvesAndCountsTheInertiaOfIndefiniteMatrices) {
  std::mt19937 rng(7);
  std::normal_distribution<double> normal;
  for (int n : {1, 2, 5, 30}) {
    Eigen::MatrixXd a(n, n);
    for (int i = 0; i < n; ++i) {
      for (int j = 0; j <= i; ++j) a(i, j) = a(j, i) = normal(rng);
    }
    DenseLdlt f(n);
    f.Factorize(a);
    ExpectInertia(f.inertia(), EigenInertia(a, 1e-12));
    Eigen::MatrixXd b = Eigen::MatrixXd::Random(n, 3);
    Eigen::MatrixXd x = b;
    f.Solve(x);
    EXPECT_LT((a * x - b).norm(), 1e-10 * b.norm()) << "n = " << n;
  }
}

// A saddle point with a zero diagonal block takes 2 x 2 pivots; a
// singular matrix shows its zero pivots.
TEST(DenseLdlt, TwoByTwoPivotsAndZeroPivots) {
  Eigen::MatrixXd kkt = Eigen::MatrixXd::Zero(5, 5);
  kkt.topLeftCorner(3, 3) = Eigen::Vector3d(0, 0, 0).asDiagonal();
  kkt.block(3, 0, 2, 3) << 1, 2, 0, 0, 1, 3;
  kkt.block(0, 3, 3, 2) = kkt.block(3, 0, 2, 3).transpose();
  DenseLdlt f(5);
  f.Factorize(kkt);
  ExpectInertia(f.inertia(), EigenInertia(kkt, 1e-12));
  EXPECT_EQ(f.inertia().zero, 1);  // W = 0 on the null space of J.
  kkt(2, 2) = 1;  // Now W is positive on it: inertia (3, 2, 0).
  f.Factorize(kkt);
  ExpectInertia(f.inertia(), {3, 2, 0});
  Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(5, 1, 5);
  Eigen::VectorXd x = b;
  f.Solve(x);
  EXPECT_LT((kkt * x - b).norm(), 1e-12 * b.norm());
  Eigen::Matrix2d swap;
  swap << 0, 1, 1, 0;
  f.Factorize(swap);
  ExpectInertia(f.inertia(), {1, 1, 0});
}

struct Case {
  std::string problem, transcription;
  host::OptionList options;
};

class BlockKktOf : public ::testing::TestWithParam<Case> {};

// K of the NLP at its initial point, with multipliers 0.1, as BlockKkt and
// as a dense matrix, for two diagonals D_w: beyond the Hessian's largest
// row sum (Gershgorin: W + D_w is positive definite, and K has n positive
// and m negative eigenvalues), and 1e-3 (the Hessian's own inertia shows).
// The block solve is backward stable after refinement and matches the
// dense one, and the block inertia the eigenvalues'.
TEST_P(BlockKktOf, MatchesTheDenseMatrix) {
  const testing::Transcribed cell = testing::Transcribe(
      GetParam().problem, GetParam().transcription, GetParam().options, 8);
  ASSERT_NE(cell.nlp, nullptr) << cell.error;
  TranscribedNlp* nlp = cell.nlp.get();
  StageView view;
  ASSERT_TRUE(nlp->Stages(&view));
  const NlpDims d = nlp->dims();
  std::vector<int> jr(d.nnz_jac), jc(d.nnz_jac), hr(d.nnz_hess), hc(d.nnz_hess);
  nlp->JacobianStructure(jr.data(), jc.data());
  nlp->HessianStructure(hr.data(), hc.data());
  std::vector<double> z(d.n), jv(d.nnz_jac), hv(d.nnz_hess), lambda(d.m, 0.1);
  nlp->InitialPoint(z.data());
  ASSERT_EQ(nlp->EvalJacobian(z.data(), jv.data()), EvalStatus::kOk);
  ASSERT_EQ(nlp->EvalHessian(z.data(), 1.0, lambda.data(), hv.data()),
            EvalStatus::kOk);
  BlockKkt kkt(view, d, jr.data(), jc.data(), hr.data(), hc.data());
  EXPECT_EQ(kkt.num_stages(), view.num_stages());
  double gershgorin = 0;
  {
    std::vector<double> row(d.n, 0.0);
    for (int e = 0; e < d.nnz_hess; ++e) {
      row[hr[e]] += std::abs(hv[e]);
      if (hr[e] != hc[e]) row[hc[e]] += std::abs(hv[e]);
    }
    for (double v : row) gershgorin = std::max(gershgorin, v);
  }
  for (double w : {gershgorin + 1, 1e-3}) {
    const std::vector<double> dw(d.n, w), dc(d.m, 1e-8);
    kkt.Factorize(jv.data(), hv.data(), dw.data(), dc.data());
    Eigen::MatrixXd k = Eigen::MatrixXd::Zero(d.n + d.m, d.n + d.m);
    for (int e = 0; e < d.nnz_jac; ++e) {
      k(d.n + jr[e], jc[e]) += jv[e];
      k(jc[e], d.n + jr[e]) += jv[e];
    }
    for (int e = 0; e < d.nnz_hess; ++e) {
      k(hr[e], hc[e]) += hv[e];
      if (hr[e] != hc[e]) k(hc[e], hr[e]) += hv[e];
    }
    for (int j = 0; j < d.n; ++j) k(j, j) += w;
    for (int r = 0; r < d.m; ++r) k(d.n + r, d.n + r) -= 1e-8;
    // The inertia, up to the eigenvalues within 1e-8 of ||K|| of zero, whose
    // signs this precision does not settle.
    const Inertia want = EigenInertia(k, 0);
    const Inertia unsettled = EigenInertia(k, 1e-8 * k.norm());
    const Inertia got = kkt.inertia();
    EXPECT_EQ(got.zero, 0);
    EXPECT_LE(std::abs(got.positive - want.positive), unsettled.zero);
    EXPECT_LE(std::abs(got.negative - want.negative), unsettled.zero);
    if (w > 1e-3) ExpectInertia(got, {d.n, d.m, 0});
    const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(d.n + d.m, -1, 1);
    const Eigen::VectorXd dense = k.fullPivLu().solve(r);
    Eigen::VectorXd x = r;
    EXPECT_LT(kkt.Solve(x.data()), 1e-14) << "D_w = " << w;
    EXPECT_LT((x - dense).norm(), 1e-8 * dense.norm()) << "D_w = " << w;
    // The backward error by the dense matrix, not by BlockKkt's own sums.
    const double backward =
        (r - k * x).lpNorm<Eigen::Infinity>() /
        (k.rowwise().lpNorm<1>().maxCoeff() * x.lpNorm<Eigen::Infinity>() +
         r.lpNorm<Eigen::Infinity>());
    EXPECT_LT(backward, 1e-14) << "D_w = " << w;
  }
}

std::string Name(const ::testing::TestParamInfo<Case>& info) {
  std::string s = info.param.problem + "_" + info.param.transcription;
  for (const auto& [key, v] : info.param.options) s += "_" + v;
  for (char& c : s) {
    if (c == '-') c = '_';
  }
  return s;
}

// Free final time (goddard-rocket, brachistochrone) gives the border.
INSTANTIATE_TEST_SUITE_P(
    Staged, BlockKktOf,
    ::testing::Values(
        Case{"cartpole", "hermite-simpson", {}},
        Case{"cartpole", "hermite-simpson", {{"form", "compressed"}}},
        Case{"cartpole", "multiple-shooting", {{"integrator", "rk4"}}},
        Case{"cartpole", "direct-transcription", {}},
        Case{"cartpole", "orthogonal-collocation", {}},
        Case{"goddard-rocket", "hermite-simpson", {}},
        Case{"brachistochrone", "multiple-shooting", {}},
        Case{"brachistochrone", "hermite-simpson", {}}),
    Name);

}  // namespace
}  // namespace trajbench::solvers
