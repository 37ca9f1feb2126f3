// SegmentIntegrator without time derivatives (a fixed final time) computes
// the same sensitivities and Hessian as with them, except for the S
// column, row and column, which it leaves zero. The conformance tests
// check both against differences; this checks that skipping the S work
// changes nothing else, bit for bit, and that an integrator refuses the
// stages of another.
#include "integrator.h"

#include <gtest/gtest.h>

#include "problems/cartpole.h"
#include "test_models.h"
#include "trajbench/problem_model.h"

namespace trajbench::shooting {
namespace {

template <class Model>
void ExpectSameWithoutS(Method method, int substeps) {
  const OcpProblem<Model> problem(
      Options::Resolve(Model::Meta().options, {}, false));
  const int nx = problem.info().nx(), nu = problem.info().nu();
  std::vector<double> xa(nx), ua(nu), ub(nu), weight(nx);
  for (int i = 0; i < nx; ++i) {
    xa[i] = 0.1 + 0.2 * i;
    weight[i] = 1.0 - 0.3 * i;
  }
  for (int j = 0; j < nu; ++j) {
    ua[j] = 0.5 - j;
    ub[j] = -0.4 + j;
  }
  SegmentIntegrator with(problem, method, substeps, 1e-12, 50, true);
  SegmentIntegrator without(problem, method, substeps, 1e-12, 50, false);
  SegmentOutput a, b;
  with.Prepare(&a);
  without.Prepare(&b);
  std::string error;
  ASSERT_EQ(with.Integrate(0.0, 2.0, 0.25, 0.5, xa.data(), ua.data(), ub.data(),
                           true, &a, &error),
            EvalStatus::kOk)
      << error;
  ASSERT_EQ(without.Integrate(0.0, 2.0, 0.25, 0.5, xa.data(), ua.data(),
                              ub.data(), true, &b, &error),
            EvalStatus::kOk)
      << error;
  const int nq = with.nq(), iS = nq - 1;
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.cost, b.cost);
  EXPECT_EQ(a.dx.leftCols(iS), b.dx.leftCols(iS));
  EXPECT_EQ(a.dcost.head(iS), b.dcost.head(iS));
  EXPECT_TRUE(b.dx.col(iS).isZero(0.0));
  EXPECT_EQ(b.dcost(iS), 0.0);
  EXPECT_NE(a.dx.col(iS).norm(), 0.0);  // There was something to skip.
  Eigen::MatrixXd ha, hb;
  ASSERT_EQ(with.Hessian(a, weight.data(), 0.7, &ha, &error), EvalStatus::kOk);
  ASSERT_EQ(without.Hessian(b, weight.data(), 0.7, &hb, &error),
            EvalStatus::kOk);
  EXPECT_EQ(ha.topLeftCorner(iS, iS), hb.topLeftCorner(iS, iS));
  EXPECT_TRUE(hb.row(iS).isZero(0.0));
  EXPECT_TRUE(hb.col(iS).isZero(0.0));
  EXPECT_NE(ha.row(iS).norm(), 0.0);
  // The two lay out their stages differently (dk and dl are stored only
  // with S): each refuses the other's, rather than reading out of bounds.
  ASSERT_EQ(without.Hessian(a, weight.data(), 0.7, &hb, &error),
            EvalStatus::kFatal);
  EXPECT_NE(error.find("by this integrator"), std::string::npos) << error;
  EXPECT_EQ(with.Hessian(b, weight.data(), 0.7, &ha, &error),
            EvalStatus::kFatal);
}

TEST(SegmentIntegratorTest, WithoutTimeDerivativesOnlySIsZero) {
  ExpectSameWithoutS<problems::Cartpole>(Method::kRk4, 1);
  ExpectSameWithoutS<problems::Cartpole>(Method::kRk4, 3);
  ExpectSameWithoutS<problems::Cartpole>(Method::kImplicitMidpoint, 2);
  ExpectSameWithoutS<testing::KitchenSink<false>>(Method::kRk4, 2);
  ExpectSameWithoutS<testing::KitchenSink<false>>(Method::kEulerBackward, 1);
}

}  // namespace
}  // namespace trajbench::shooting
