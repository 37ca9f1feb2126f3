// The host's KKT residuals (kkt.h) on a problem whose optimum and
// multipliers are known:
//   min (z0 - 1)^2 + (z1 - 2)^2  s.t.  z0 + z1 <= 1,  -5 <= z <= 5,
// optimum z* = (0, 1), lambda* = 2 (the constraint is active), bounds
// inactive.
#include "trajbench/kkt.h"

#include <gtest/gtest.h>

#include <vector>

namespace trajbench {
namespace {

class SmallNlp final : public Nlp {
 public:
  // sign = -1 maximizes instead: the same point then needs lambda < 0,
  // which an inequality with only an upper side cannot have.
  explicit SmallNlp(double sign = 1) : sign_(sign) {}
  NlpDims dims() const noexcept override { return {2, 1, 2, 0}; }
  void Bounds(double* zl, double* zu, double* gl,
              double* gu) const noexcept override {
    zl[0] = zl[1] = -5;
    zu[0] = zu[1] = 5;
    gl[0] = -kInfinity;
    gu[0] = 1;
  }
  void InitialPoint(double* z) const noexcept override { z[0] = z[1] = 0; }
  void JacobianStructure(int* r, int* c) const noexcept override {
    r[0] = r[1] = 0;
    c[0] = 0;
    c[1] = 1;
  }
  bool has_hessian() const noexcept override { return false; }
  void HessianStructure(int*, int*) const noexcept override {}
  EvalStatus EvalF(const double* z, double* f) noexcept override {
    *f = sign_ * ((z[0] - 1) * (z[0] - 1) + (z[1] - 2) * (z[1] - 2));
    return EvalStatus::kOk;
  }
  EvalStatus EvalGradF(const double* z, double* g) noexcept override {
    g[0] = sign_ * 2 * (z[0] - 1);
    g[1] = sign_ * 2 * (z[1] - 2);
    return EvalStatus::kOk;
  }
  EvalStatus EvalG(const double* z, double* g) noexcept override {
    g[0] = z[0] + z[1];
    return EvalStatus::kOk;
  }
  EvalStatus EvalJacobian(const double*, double* v) noexcept override {
    v[0] = v[1] = 1;
    return EvalStatus::kOk;
  }
  EvalStatus EvalHessian(const double*, double, const double*,
                         double*) noexcept override {
    return EvalStatus::kOk;
  }
  const char* last_error() const noexcept override { return ""; }

 private:
  double sign_;
};

TEST(Kkt, TheOptimumHasZeroResidualsWithEstimatedMultipliers) {
  SmallNlp nlp;
  const double z[] = {0, 1};
  KktResiduals k = ComputeKkt(nlp, z, nullptr, 1e-8);
  EXPECT_EQ(k.error, "");
  EXPECT_EQ(k.multipliers, "least_squares");
  EXPECT_EQ(k.primal, 0.0);
  EXPECT_LT(k.stationarity, 1e-12);
  EXPECT_LT(k.complementarity, 1e-12);
}

TEST(Kkt, TheOptimumHasZeroResidualsWithTheRightMultipliers) {
  SmallNlp nlp;
  const double z[] = {0, 1};
  Multipliers given{{2.0}, {0, 0}, {0, 0}};
  KktResiduals k = ComputeKkt(nlp, z, &given, 1e-8);
  EXPECT_EQ(k.multipliers, "solver");
  EXPECT_LT(k.stationarity, 1e-15);
  // Wrong multipliers show as a stationarity residual: |grad L| = 1.
  given.constraints = {1.0};
  EXPECT_NEAR(ComputeKkt(nlp, z, &given, 1e-8).stationarity, 1.0, 1e-15);
}

// A feasible point that is not a minimizer: (0.5, 0.5), on the constraint.
// grad f = (-1, -3); the best lambda = 2 leaves (1, -1).
TEST(Kkt, AFeasibleNonMinimizerHasItsStationarityResidual) {
  SmallNlp nlp;
  const double z[] = {0.5, 0.5};
  KktResiduals k = ComputeKkt(nlp, z, nullptr, 1e-8);
  EXPECT_EQ(k.primal, 0.0);
  EXPECT_NEAR(k.stationarity, 1.0, 1e-12);
  // An interior point away from the constraint: nothing active, the whole
  // gradient remains (grad f = (-2, -4) at (0, 0)).
  const double inside[] = {0, 0};
  EXPECT_NEAR(ComputeKkt(nlp, inside, nullptr, 1e-8).stationarity, 4.0, 1e-12);
}

// Maximizing: at (0, 1) the gradient is balanced only by lambda = -2, the
// wrong sign for an upper-side inequality, which is a dual infeasibility.
TEST(Kkt, AWrongSignMultiplierIsADualInfeasibility) {
  SmallNlp nlp(-1);
  const double z[] = {0, 1};
  KktResiduals k = ComputeKkt(nlp, z, nullptr, 1e-8);
  EXPECT_NEAR(k.stationarity, 2.0, 1e-12);
}

TEST(Kkt, PrimalInfeasibilityIsTheLargestViolation) {
  SmallNlp nlp;
  const double z[] = {6, 1};  // z0 over its bound by 1, g over by 6.
  EXPECT_NEAR(ComputeKkt(nlp, z, nullptr, 1e-8).primal, 6.0, 1e-15);
}

}  // namespace
}  // namespace trajbench
