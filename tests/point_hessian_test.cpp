// OcpProblem's point Hessians over the inputs that enter nonlinearly
// (problem_model.h, second_order.h): which inputs those are, and that
// the compressed evaluation equals the dense SecondOrder<nz> one entry for
// entry, for the cart-pole and for models whose dynamics branch on a state,
// including at points whose branch construction did not see.
#include <gtest/gtest.h>

#include <random>
#include <vector>

#include "problems/cartpole.h"
#include "trajbench/problem_model.h"

namespace trajbench {
namespace {

// x0' = x1^2 where x0 > threshold / 100, else x2^2; x1' = u, x2' = t x0
// (bilinear). Both branches are inside the state box [0, 1] of x0.
template <int threshold>
struct BranchModel {
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "branch";
    return m;
  }
  explicit BranchModel(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"a", "b", "c"};
    i.control_names = {"u"};
    i.x_lower = {0.0, -kInfinity, -kInfinity};
    i.x_upper = {1.0, kInfinity, kInfinity};
    i.x0_lower = i.xf_lower = std::vector<double>(3, -kInfinity);
    i.x0_upper = i.xf_upper = std::vector<double>(3, kInfinity);
    i.u_lower = {-kInfinity};
    i.u_upper = {kInfinity};
    return i;
  }
  template <class S>
  Vec<S, 3> Dynamics(const S& t, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    const S a = x(0) > threshold / 100.0 ? x(1) * x(1) : x(2) * x(2);
    return Vec<S, 3>(a, u(0), t * x(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 1>& u) const {
    return u(0);  // Linear: no Hessian.
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 3>&) const {
    return S(0.0);
  }
};

// BranchModel's cost with linear dynamics and two path constraints, one of
// which branches on x0 (x1^2 where x0 > threshold / 100, else x2^2), the
// other u^2.
template <int threshold>
struct PathBranchModel : BranchModel<threshold> {
  static constexpr int kPath = 2;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "path-branch";
    return m;
  }
  explicit PathBranchModel(const Options& o) : BranchModel<threshold>(o) {}
  ProblemInfo Info() const {
    ProblemInfo i = BranchModel<threshold>::Info();
    i.num_path = kPath;  // c <= 0.
    return i;
  }
  template <class S>
  Vec<S, 3> Dynamics(const S& t, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    return Vec<S, 3>(u(0), x(0), t);
  }
  template <class S>
  Vec<S, 2> PathConstraints(const S&, const Vec<S, 3>& x,
                            const Vec<S, 1>& u) const {
    const S a = x(0) > threshold / 100.0 ? x(1) * x(1) : x(2) * x(2);
    return Vec<S, 2>(a, u(0) * u(0));
  }
};

// The dense Hessian of mu^T f + w L + nu^T c by SecondOrder<nz>,
// column-major (nu: null, or one weight per path constraint).
template <class Model>
std::vector<double> DenseHessian(const Model& m, double t, const double* x,
                                 const double* u, const double* mu, double w,
                                 const double* nu = nullptr) {
  constexpr int nx = Model::kStates, ncontrols = Model::kControls,
                nz = nx + ncontrols + 1;
  using T = SecondOrder<nz>;
  Vec<T, nx> xs;
  Vec<T, ncontrols> us;
  for (int j = 0; j < nx; ++j) xs(j) = T::Variable(x[j], j);
  for (int j = 0; j < ncontrols; ++j) us(j) = T::Variable(u[j], nx + j);
  const T ts = T::Variable(t, nz - 1);
  const Vec<T, nx> f = m.Dynamics(ts, xs, us);
  T s = w * m.RunningCost(ts, xs, us);
  for (int r = 0; r < nx; ++r) s += mu[r] * f(r);
  constexpr int kNc = internal::PathCount<Model>();
  if constexpr (kNc > 0) {
    if (nu != nullptr) {
      const Vec<T, kNc> c = m.PathConstraints(ts, xs, us);
      for (int r = 0; r < kNc; ++r) s += nu[r] * c(r);
    }
  }
  std::vector<double> h(nz * nz);
  for (int k = 0; k < nz; ++k) {
    for (int j = 0; j < nz; ++j) h[k * nz + j] = s.Hessian(j, k);
  }
  return h;
}

// Over 20 random points with x0 in [x0_lo, x0_hi]; every third trial sets
// some weights to zero (those terms are left out of the evaluation and of
// its check), and models with path constraints get their weights nu.
template <class Model>
void ExpectCompressedEqualsDense(const OcpProblem<Model>& p, double x0_lo,
                                 double x0_hi) {
  constexpr int nx = Model::kStates, nu = Model::kControls, nz = nx + nu + 1;
  constexpr int nc = internal::PathCount<Model>();
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0.0, 1.0);
  std::uniform_real_distribution<double> first(x0_lo, x0_hi);
  for (int trial = 0; trial < 20; ++trial) {
    double x[nx], u[nu], mu[nx], path[nc > 0 ? nc : 1], hess[nz * nz];
    for (double& v : x) v = noise(rng);
    x[0] = first(rng);
    for (double& v : u) v = noise(rng);
    for (double& v : mu) v = noise(rng);
    for (double& v : path) v = noise(rng);
    double w = noise(rng);
    if (trial % 3 == 1) {
      mu[0] = 0.0;
      path[0] = 0.0;
    } else if (trial % 3 == 2) {
      w = 0.0;
      path[nc > 1 ? 1 : 0] = 0.0;
    }
    const double t = 0.3 + 0.1 * trial;
    const double* nu_ptr = nc > 0 ? path : nullptr;
    ASSERT_EQ(p.PointHessian(t, x, u, mu, w, nu_ptr, hess), EvalStatus::kOk);
    const std::vector<double> dense =
        DenseHessian(p.model(), t, x, u, mu, w, nu_ptr);
    for (int e = 0; e < nz * nz; ++e) {
      EXPECT_NEAR(hess[e], dense[e], 1e-13 * (1 + std::abs(dense[e])))
          << "trial " << trial << ", entry " << e;
    }
  }
}

TEST(PointHessian, CartPoleEntersThroughThetaItsRateAndTheForce) {
  OcpProblem<problems::Cartpole> p(
      Options::Resolve(problems::Cartpole::Meta().options, {}, false));
  // z = (x, theta, x', theta', u, t): the accelerations are nonlinear in
  // theta, theta' and u (u cos theta), the cost in u.
  EXPECT_EQ(p.hessian_inputs(), (std::vector<int>{1, 3, 4}));
  ExpectCompressedEqualsDense(p, -3.0, 3.0);
}

TEST(PointHessian, BothBranchesOfAModelAreSeen) {
  OcpProblem<BranchModel<50>> p(Options{});
  // x1 and x2 from the two branches (x0 = 0.75 and 0.5, 0.2 at
  // construction), x0 and t from the bilinear t x0.
  EXPECT_EQ(p.hessian_inputs(), (std::vector<int>{0, 1, 2, 4}));
  ExpectCompressedEqualsDense(p, 0.0, 1.0);
}

TEST(PointHessian, PathConstraintsAndZeroWeightsAreExact) {
  // Construction sees only the branch x0 <= 0.9 of c0: x2 and u are the
  // inputs; points beyond 0.9 with a nonzero weight on c0 reach x1 and
  // are evaluated over every input, those with nu_0 = 0 need not be.
  OcpProblem<PathBranchModel<90>> p(Options{});
  EXPECT_EQ(p.hessian_inputs(), (std::vector<int>{2, 3}));
  ExpectCompressedEqualsDense(p, 0.0, 1.0);
  ExpectCompressedEqualsDense(p, 0.92, 1.0);
}

TEST(PointHessian, ABranchUnseenAtConstructionIsStillExact) {
  OcpProblem<BranchModel<90>> p(Options{});
  // x0 > 0.9 at none of the points of construction: x1 is not among the
  // inputs, and the points beyond 0.9 are evaluated over every input.
  EXPECT_EQ(p.hessian_inputs(), (std::vector<int>{0, 2, 4}));
  ExpectCompressedEqualsDense(p, 0.85, 1.0);
}

}  // namespace
}  // namespace trajbench
