// The marionette (problems/marionette.h): its per-spring Hessian hooks
// against the dense nested AD that OcpProblem uses without them.
#include "problems/marionette.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

namespace trajbench {
namespace {

// The marionette's math without its Hessian hooks: OcpProblem falls back to
// dense nested AD over all of z (affordable for 3 masses, nz = 17).
template <int kMasses>
class DenseMarionette {
 public:
  using M = problems::Marionette<kMasses>;
  static constexpr int kStates = M::kStates;
  static constexpr int kControls = M::kControls;
  static PluginMeta Meta() { return M::Meta(); }
  explicit DenseMarionette(const Options& p) : m_(p) {}
  ProblemInfo Info() const { return m_.Info(); }
  template <class S>
  Vec<S, kStates> Dynamics(const S& t, const Vec<S, kStates>& x,
                           const Vec<S, 2>& u) const {
    return m_.Dynamics(t, x, u);
  }
  template <class S>
  S RunningCost(const S& t, const Vec<S, kStates>& x,
                const Vec<S, 2>& u) const {
    return m_.RunningCost(t, x, u);
  }
  template <class S>
  S TerminalCost(const S& t, const Vec<S, kStates>& x) const {
    return m_.TerminalCost(t, x);
  }

 private:
  M m_;
};

double MaxAbsDiff(const std::vector<double>& a, const std::vector<double>& b,
                  double* scale) {
  double d = 0;
  *scale = 0;
  for (size_t i = 0; i < a.size(); ++i) {
    d = std::max(d, std::abs(a[i] - b[i]));
    *scale = std::max(*scale, std::abs(b[i]));
  }
  return d;
}

TEST(Marionette, SpringHessiansEqualDenseNestedAd) {
  using Sparse = OcpProblem<problems::Marionette<3>>;
  using Dense = OcpProblem<DenseMarionette<3>>;
  const Options p =
      Options::Resolve(problems::Marionette<3>::Meta().options, {}, false);
  Sparse sparse(p);
  Dense dense(p);
  constexpr int nx = Sparse::kNx, nz = Sparse::kNz;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> d(-2.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<double> x(nx), u(2), mu(nx);
    for (double& v : x) v = d(rng);
    for (double& v : u) v = d(rng);
    for (double& v : mu) v = d(rng);
    const double t = 1.0, w = d(rng);
    std::vector<double> hs(nz * nz), hd(nz * nz);
    ASSERT_EQ(sparse.PointHessian(t, x.data(), u.data(), mu.data(), w, nullptr,
                                  hs.data()),
              EvalStatus::kOk);
    ASSERT_EQ(dense.PointHessian(t, x.data(), u.data(), mu.data(), w, nullptr,
                                 hd.data()),
              EvalStatus::kOk);
    double scale = 0;
    double diff = MaxAbsDiff(hs, hd, &scale);
    EXPECT_LE(diff, 1e-12 * scale) << trial;
    EXPECT_GT(scale, 0);
    std::vector<double> ts((nx + 1) * (nx + 1)), td(ts.size());
    ASSERT_EQ(sparse.TerminalHessian(2.0, x.data(), w, ts.data()),
              EvalStatus::kOk);
    ASSERT_EQ(dense.TerminalHessian(2.0, x.data(), w, td.data()),
              EvalStatus::kOk);
    diff = MaxAbsDiff(ts, td, &scale);
    EXPECT_LE(diff, 1e-12 * scale) << trial;
  }
}

}  // namespace
}  // namespace trajbench
