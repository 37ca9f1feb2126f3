// Each interpolant reproduces the polynomials of its degree exactly.
#include "trajbench/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajbench {
namespace {

Trajectory OnKnots(std::vector<double> t, double (*x)(double),
                   double (*dx)(double), double (*u)(double)) {
  Trajectory tr;
  tr.nx = 1;
  tr.nu = 1;
  tr.t = t;
  for (size_t k = 0; k < t.size(); ++k) {
    tr.x.push_back(x(t[k]));
    tr.xdot.push_back(dx(t[k]));
    tr.u.push_back(u(t[k]));
    if (k + 1 < t.size()) tr.u_mid.push_back(u(0.5 * (t[k] + t[k + 1])));
  }
  return tr;
}

const std::vector<double> kKnots = {0.0, 0.3, 0.35, 1.0, 2.2};

TEST(Trajectory, CubicHermiteReproducesACubic) {
  auto x = [](double t) { return t * t * t - 2 * t + 1; };
  auto dx = [](double t) { return 3 * t * t - 2; };
  auto u = [](double t) { return 1 - t + 4 * t * t; };
  Trajectory tr = OnKnots(kKnots, x, dx, u);
  tr.state_interpolation = StateInterpolation::kCubicHermite;
  tr.control_interpolation = ControlInterpolation::kQuadraticMidpoint;
  ASSERT_EQ(tr.Validate(), "");
  for (double t = 0; t <= 2.2; t += 0.0137) {
    double xs, dxs, us;
    tr.State(t, &xs);
    tr.StateRate(t, &dxs);
    tr.Control(t, &us);
    EXPECT_NEAR(xs, x(t), 1e-12) << t;
    EXPECT_NEAR(dxs, dx(t), 1e-11) << t;
    EXPECT_NEAR(us, u(t), 1e-12) << t;
  }
}

TEST(Trajectory, QuadraticStateAndLinearControl) {
  auto x = [](double t) { return 2 * t * t - t; };
  auto dx = [](double t) { return 4 * t - 1; };
  auto u = [](double t) { return 3 - 2 * t; };
  Trajectory tr = OnKnots(kKnots, x, dx, u);
  tr.state_interpolation = StateInterpolation::kQuadratic;
  tr.control_interpolation = ControlInterpolation::kLinear;
  for (double t = 0; t <= 2.2; t += 0.0137) {
    double xs, dxs, us;
    tr.State(t, &xs);
    tr.StateRate(t, &dxs);
    tr.Control(t, &us);
    EXPECT_NEAR(xs, x(t), 1e-12) << t;
    EXPECT_NEAR(dxs, dx(t), 1e-12) << t;
    EXPECT_NEAR(us, u(t), 1e-12) << t;
  }
}

TEST(Trajectory, ZeroOrderHoldAndIntervals) {
  auto f = [](double t) { return t; };
  Trajectory tr = OnKnots(kKnots, f, f, f);
  tr.control_interpolation = ControlInterpolation::kZeroOrderHold;
  double u;
  tr.Control(0.32, &u);
  EXPECT_EQ(u, 0.3);
  tr.Control(2.2, &u);
  EXPECT_EQ(u, 2.2);
  EXPECT_EQ(tr.Interval(-1), 0);
  EXPECT_EQ(tr.Interval(0.3), 1);
  EXPECT_EQ(tr.Interval(2.2), 3);
  EXPECT_EQ(tr.Interval(5), 3);
}

// Two Lagrange segments of 4 knots each (sharing knot 3): a cubic state
// and its rate reproduced everywhere; the control polynomial through the
// segment's knots but its last (Radau) is a quadratic, reproduced there and
// extrapolated to the knot it leaves out, t_f included.
TEST(Trajectory, LagrangeSegmentsReproduceTheirDegree) {
  auto x = [](double t) { return t * t * t - 2 * t + 1; };
  auto dx = [](double t) { return 3 * t * t - 2; };
  auto u = [](double t) { return 1 - t + 4 * t * t; };
  const std::vector<double> knots = {0.0, 0.1, 0.5, 0.9, 1.2, 1.7, 2.5};
  Trajectory tr = OnKnots(knots, x, dx, u);
  tr.xdot.clear();
  tr.u_mid.clear();
  tr.state_interpolation = StateInterpolation::kLagrange;
  tr.control_interpolation = ControlInterpolation::kLagrange;
  tr.segment_start = {0, 3};
  tr.lagrange_control_first = true;
  tr.lagrange_control_last = false;
  // The control it leaves out, at t_f, carries nothing.
  tr.u[6] = 1e6;
  ASSERT_EQ(tr.Validate(), "");
  EXPECT_EQ(tr.Segment(0.9), 1);
  EXPECT_EQ(tr.Segment(0.89), 0);
  EXPECT_EQ(tr.Segment(3.0), 1);
  for (double t = -0.1; t <= 2.6; t += 0.0137) {
    double xs, dxs, us;
    tr.State(t, &xs);
    tr.StateRate(t, &dxs);
    tr.Control(t, &us);
    EXPECT_NEAR(xs, x(t), 1e-12) << t;
    EXPECT_NEAR(dxs, dx(t), 1e-11) << t;
    EXPECT_NEAR(us, u(t), 1e-11) << t;
  }
  double us;
  tr.Control(2.5, &us);
  EXPECT_NEAR(us, u(2.5), 1e-11);
  // Gauss: neither end is a control node; one segment of 3 knots has one.
  tr.segment_start = {0, 2, 4};
  tr.lagrange_control_first = false;
  tr.lagrange_control_last = false;
  tr.u[1] = 7.5;
  ASSERT_EQ(tr.Validate(), "");
  tr.Control(0.0, &us);
  EXPECT_EQ(us, 7.5);  // The constant through the one node, knot 1.
}

TEST(Trajectory, ValidateNamesWhatIsWrong) {
  auto f = [](double t) { return t; };
  Trajectory tr = OnKnots({0.0, 1.0, 1.0}, f, f, f);
  EXPECT_EQ(tr.Validate(), "knot times are not strictly increasing at knot 2");
  tr = OnKnots(kKnots, f, f, f);
  tr.state_interpolation = StateInterpolation::kCubicHermite;
  tr.xdot.pop_back();
  EXPECT_EQ(tr.Validate(), "the state interpolant needs xdot at every knot");
  tr = OnKnots(kKnots, f, f, f);
  tr.state_interpolation = StateInterpolation::kLagrange;
  EXPECT_EQ(tr.Validate(),
            "the Lagrange interpolant needs segments starting at knot 0");
  tr.control_interpolation = ControlInterpolation::kLagrange;
  tr.segment_start = {0, 3};
  tr.lagrange_control_first = tr.lagrange_control_last = false;
  EXPECT_EQ(tr.Validate(),
            "Lagrange segment 1 (knots 3 to 4) needs 2 to 64 knots, with at "
            "least one control node");
}

}  // namespace
}  // namespace trajbench
