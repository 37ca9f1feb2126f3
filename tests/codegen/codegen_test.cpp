// Generated derivative code (trajbench/codegen.h) against SecondOrder, the
// forward-mode evaluation it replaces: every built-in model, and the test
// models of codegen_models.h for what the built-in ones do not exercise
// (every function, a parameter that changes the tape, branches, infinite
// derivatives of a zero-weight term). The point Hessians must agree to
// rounding at random points of each problem's box, with random weights.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "codegen_models.h"
#include "models.h"
#include "trajbench/trace.h"
#include "trajbench_generated_derivatives.h"
#include "trajbench_generated_test_derivatives.h"

namespace trajbench {
namespace {

template <class Model>
using Generated = OcpProblem<Model, generated::PointDerivatives<Model>>;

template <class Model>
Options Parameters(
    const std::vector<std::pair<std::string, std::string>>& overrides = {}) {
  return Options::Resolve(Model::Meta().options, overrides, false);
}

struct Point {
  double t;
  std::vector<double> x, u, mu, nu;
  double w;
};

// A point of the box (a standard normal coordinate where a bound is
// infinite), its time in the horizon, and weights from a standard normal;
// nu is empty (null) for every other point.
Point RandomPoint(const ProblemInfo& info, std::mt19937& rng, int k) {
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  auto pick = [&](double lo, double hi) {
    return std::isfinite(lo) && std::isfinite(hi) ? lo + unit(rng) * (hi - lo)
                                                  : normal(rng);
  };
  Point p;
  const double tf =
      std::isfinite(info.final_time) ? info.final_time : info.initial_time + 1;
  p.t = info.initial_time + unit(rng) * (tf - info.initial_time);
  for (int j = 0; j < info.nx(); ++j) {
    p.x.push_back(pick(info.x_lower[j], info.x_upper[j]));
    p.mu.push_back(normal(rng));
  }
  for (int j = 0; j < info.nu(); ++j) {
    p.u.push_back(pick(info.u_lower[j], info.u_upper[j]));
  }
  if (k % 2 == 0) {
    for (int r = 0; r < info.num_path; ++r) p.nu.push_back(normal(rng));
  }
  p.w = normal(rng);
  return p;
}

// The largest difference of the two problems' point Hessians at p,
// relative to 1 + the largest entry; both must give the same status.
double Difference(const Problem& a, const Problem& b, const Point& p,
                  EvalStatus* status) {
  const ProblemInfo& info = a.info();
  const int nz = info.nx() + info.nu() + 1;
  std::vector<double> ha(nz * nz, NAN), hb(nz * nz, NAN);
  const double* nu = p.nu.empty() ? nullptr : p.nu.data();
  const EvalStatus sa = a.PointHessian(p.t, p.x.data(), p.u.data(), p.mu.data(),
                                       p.w, nu, ha.data());
  const EvalStatus sb = b.PointHessian(p.t, p.x.data(), p.u.data(), p.mu.data(),
                                       p.w, nu, hb.data());
  EXPECT_EQ(sa, sb) << info.name;
  *status = sa;
  if (sa != EvalStatus::kOk || sb != EvalStatus::kOk) return 0.0;
  double diff = 0.0, scale = 1.0;
  for (int i = 0; i < nz * nz; ++i) {
    diff = std::max(diff, std::abs(ha[i] - hb[i]));
    scale = std::max(scale, std::abs(hb[i]));
  }
  return diff / scale;
}

// Generated against SecondOrder at `points` random points; returns the
// largest relative difference. Most points must evaluate (a difference of
// failed evaluations is 0).
template <class Model>
double MaxDifference(const Options& parameters, int points,
                     bool* used_generated) {
  const Generated<Model> generated(parameters);
  const OcpProblem<Model> reference(parameters);
  *used_generated = generated.uses_generated_code();
  std::mt19937 rng(7);
  double worst = 0.0;
  int evaluated = 0;
  for (int k = 0; k < points; ++k) {
    EvalStatus status;
    const Point p = RandomPoint(reference.info(), rng, k);
    worst = std::max(worst, Difference(generated, reference, p, &status));
    if (status == EvalStatus::kOk) ++evaluated;
  }
  EXPECT_GE(evaluated, points / 2) << reference.info().name;
  return worst;
}

constexpr double kRounding = 1e-11;

template <class Model>
void ExpectBuiltinAgrees(const char* name) {
  bool used = false;
  const double diff = MaxDifference<Model>(Parameters<Model>(), 50, &used);
  // Models with Hessian hooks keep them; every other built-in model has
  // code generated from its default parameters.
  EXPECT_EQ(used, !HasHessianHooks<Model>()) << name;
  EXPECT_LE(diff, kRounding) << name;
}

TEST(GeneratedCodeTest, EveryBuiltinModelAgreesWithSecondOrder) {
#define TRAJBENCH_CHECK(Model) ExpectBuiltinAgrees<problems::Model>(#Model)
  (TRAJBENCH_BUILTIN_MODELS(TRAJBENCH_CHECK));
#undef TRAJBENCH_CHECK
}

TEST(GeneratedCodeTest, OtherParameterValuesUseTheSameCode) {
  bool used = false;
  const double diff = MaxDifference<problems::Cartpole>(
      Parameters<problems::Cartpole>(
          {{"m_pole", "0.7"}, {"length", "1.3"}, {"gravity", "3.7"}}),
      50, &used);
  EXPECT_TRUE(used);
  EXPECT_LE(diff, kRounding);
  const double diff2 = MaxDifference<testing::EveryFunction>(
      Parameters<testing::EveryFunction>({{"power", "3"}, {"scale", "-2"}}), 50,
      &used);
  EXPECT_TRUE(used);
  EXPECT_LE(diff2, kRounding);
}

TEST(GeneratedCodeTest, EveryFunctionAgreesWithSecondOrder) {
  bool used = false;
  const double diff = MaxDifference<testing::EveryFunction>(
      Parameters<testing::EveryFunction>(), 200, &used);
  EXPECT_TRUE(used);
  EXPECT_LE(diff, kRounding);
}

TEST(GeneratedCodeTest, AParameterThatChangesTheTapeFallsBack) {
  // pow(a, 1) is a: no pow node, another tape than the generated one.
  bool used = true;
  const double diff = MaxDifference<testing::EveryFunction>(
      Parameters<testing::EveryFunction>({{"power", "1"}}), 20, &used);
  EXPECT_FALSE(used);
  EXPECT_LE(diff, kRounding);
}

TEST(GeneratedCodeTest, PointsOnOtherBranchesAgree) {
  // The box [-1, 2]^3 puts about a third of the points on the other side
  // of x_0 > 0 and a sixth on the other side of |x_1 - 0.3|; without the
  // guards the generated code would differ there.
  const Generated<testing::Branchy> generated(Options{});
  const OcpProblem<testing::Branchy> reference(Options{});
  EXPECT_TRUE(generated.uses_generated_code());
  std::mt19937 rng(3);
  int other = 0;
  for (int k = 0; k < 200; ++k) {
    const Point p = RandomPoint(reference.info(), rng, k);
    if (p.x[0] <= 0 || p.x[1] < 0.3) ++other;
    EvalStatus status;
    EXPECT_LE(Difference(generated, reference, p, &status), kRounding)
        << "x = (" << p.x[0] << ", " << p.x[1] << ")";
    EXPECT_EQ(status, EvalStatus::kOk);
  }
  EXPECT_GE(other, 50);
}

TEST(GeneratedCodeTest, ANonFiniteZeroWeightTermFallsBack) {
  const Generated<testing::ZeroWeightSqrt> generated(Options{});
  const OcpProblem<testing::ZeroWeightSqrt> reference(Options{});
  EXPECT_TRUE(generated.uses_generated_code());
  Point p{0.5, {0.0, 0.4}, {0.3}, {0.7, 0.0}, {}, 1.0};
  EvalStatus status;
  // At x_0 = 0 the adjoint sweep multiplies sqrt's infinite derivatives by
  // the zero weight (NaN); SecondOrder skips the term.
  EXPECT_EQ(Difference(generated, reference, p, &status), 0.0);
  EXPECT_EQ(status, EvalStatus::kOk);
  // With a weight the Hessian is infinite: an evaluation error for both.
  p.mu[1] = 1.0;
  Difference(generated, reference, p, &status);
  EXPECT_EQ(status, EvalStatus::kEvalError);
}

TEST(GeneratedCodeTest, TracingWithoutATapeIsAnError) {
  try {
    const codegen::Traced a = codegen::Traced::Input(1.0, 0);
    FAIL() << "no exception, value " << a.value();
  } catch (const std::logic_error& e) {
    EXPECT_NE(std::string(e.what()).find("without a tape"), std::string::npos);
  }
}

}  // namespace
}  // namespace trajbench
