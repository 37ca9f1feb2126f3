// HessianPattern: a scalar that carries a value and two structural sets of
// the inputs z_0 .. z_63: those it depends on (`lin`) and those that enter
// it nonlinearly (`nl`, the inputs of some nonzero second derivative). A
// model evaluated on it yields the inputs on which the Hessian of a point
// function can be nonzero; every other row and column of that Hessian is
// zero wherever the model takes the same branches. OcpProblem evaluates its
// point Hessians over those inputs only (problem_model.h).
//
// Rules (the structural counterpart of SecondOrder's, second_order.h):
//   u + v, u - v:   lin = lin_u | lin_v,  nl = nl_u | nl_v;
//   u * v:          nl = nl_u | nl_v | (lin_u | lin_v) when both depend on
//                   inputs (the cross terms g_u g_v^T + g_v g_u^T);
//   c * u, u / c:   as u;
//   phi(u):         nl = nl_u | lin_u for every nonlinear phi; abs, fabs
//                   are piecewise linear: nl = nl_u;
//   phi(u, v):      (atan2, hypot) nl = nl_u | nl_v | lin_u | lin_v.
// The value is computed as with doubles, so that a model's branches on its
// arguments take the branch of the point evaluated.
#ifndef TRAJBENCH_HESSIAN_PATTERN_H_
#define TRAJBENCH_HESSIAN_PATTERN_H_

#include <Eigen/Core>
#include <cmath>
#include <cstdint>

namespace trajbench {

struct HessianPattern {
  using Mask = std::uint64_t;
  double v = 0.0;
  Mask lin = 0;  // Inputs this scalar depends on.
  Mask nl = 0;   // Inputs of its nonzero second derivatives.

  HessianPattern() = default;
  HessianPattern(double value) : v(value) {}  // NOLINT: implicit by design.
  // The input z_index (index < 64) with value `value`.
  static HessianPattern Variable(double value, int index) {
    HessianPattern s(value);
    s.lin = Mask{1} << index;
    return s;
  }
  double value() const { return v; }

  static HessianPattern Make(double v, Mask lin, Mask nl) {
    HessianPattern r(v);
    r.lin = lin;
    r.nl = nl;
    return r;
  }
  // phi(a) for a nonlinear phi.
  static HessianPattern Nonlinear(const HessianPattern& a, double value) {
    return Make(value, a.lin, a.nl | a.lin);
  }
  static HessianPattern Nonlinear(const HessianPattern& a,
                                  const HessianPattern& b, double value) {
    return Make(value, a.lin | b.lin, a.nl | b.nl | a.lin | b.lin);
  }

  HessianPattern& operator+=(const HessianPattern& b) {
    return *this = *this + b;
  }
  HessianPattern& operator-=(const HessianPattern& b) {
    return *this = *this - b;
  }
  HessianPattern& operator*=(const HessianPattern& b) {
    return *this = *this * b;
  }
  HessianPattern& operator/=(const HessianPattern& b) {
    return *this = *this / b;
  }

  friend HessianPattern operator+(const HessianPattern& a) { return a; }
  friend HessianPattern operator-(const HessianPattern& a) {
    return Make(-a.v, a.lin, a.nl);
  }
  friend HessianPattern operator+(const HessianPattern& a,
                                  const HessianPattern& b) {
    return Make(a.v + b.v, a.lin | b.lin, a.nl | b.nl);
  }
  friend HessianPattern operator-(const HessianPattern& a,
                                  const HessianPattern& b) {
    return Make(a.v - b.v, a.lin | b.lin, a.nl | b.nl);
  }
  friend HessianPattern operator*(const HessianPattern& a,
                                  const HessianPattern& b) {
    const Mask cross = (a.lin != 0 && b.lin != 0) ? (a.lin | b.lin) : 0;
    return Make(a.v * b.v, a.lin | b.lin, a.nl | b.nl | cross);
  }
  friend HessianPattern operator/(const HessianPattern& a,
                                  const HessianPattern& b) {
    // a * (1 / b): 1 / b is nonlinear in b.
    return a * Nonlinear(b, 1.0 / b.v);
  }
  // Mixed with doubles through the implicit constructor: a constant has
  // empty sets, so the rules above reduce to "as u".

  friend bool operator<(const HessianPattern& a, const HessianPattern& b) {
    return a.v < b.v;
  }
  friend bool operator>(const HessianPattern& a, const HessianPattern& b) {
    return a.v > b.v;
  }
  friend bool operator<=(const HessianPattern& a, const HessianPattern& b) {
    return a.v <= b.v;
  }
  friend bool operator>=(const HessianPattern& a, const HessianPattern& b) {
    return a.v >= b.v;
  }
  friend bool operator==(const HessianPattern& a, const HessianPattern& b) {
    return a.v == b.v;
  }
  friend bool operator!=(const HessianPattern& a, const HessianPattern& b) {
    return a.v != b.v;
  }

  friend HessianPattern sin(const HessianPattern& a) {
    return Nonlinear(a, std::sin(a.v));
  }
  friend HessianPattern cos(const HessianPattern& a) {
    return Nonlinear(a, std::cos(a.v));
  }
  friend HessianPattern tan(const HessianPattern& a) {
    return Nonlinear(a, std::tan(a.v));
  }
  friend HessianPattern exp(const HessianPattern& a) {
    return Nonlinear(a, std::exp(a.v));
  }
  friend HessianPattern log(const HessianPattern& a) {
    return Nonlinear(a, std::log(a.v));
  }
  friend HessianPattern sqrt(const HessianPattern& a) {
    return Nonlinear(a, std::sqrt(a.v));
  }
  friend HessianPattern tanh(const HessianPattern& a) {
    return Nonlinear(a, std::tanh(a.v));
  }
  friend HessianPattern sinh(const HessianPattern& a) {
    return Nonlinear(a, std::sinh(a.v));
  }
  friend HessianPattern cosh(const HessianPattern& a) {
    return Nonlinear(a, std::cosh(a.v));
  }
  friend HessianPattern atan(const HessianPattern& a) {
    return Nonlinear(a, std::atan(a.v));
  }
  friend HessianPattern asin(const HessianPattern& a) {
    return Nonlinear(a, std::asin(a.v));
  }
  friend HessianPattern acos(const HessianPattern& a) {
    return Nonlinear(a, std::acos(a.v));
  }
  friend HessianPattern abs(const HessianPattern& a) {
    return Make(std::abs(a.v), a.lin, a.nl);
  }
  friend HessianPattern fabs(const HessianPattern& a) { return abs(a); }
  friend HessianPattern pow(const HessianPattern& a, double p) {
    const double f = std::pow(a.v, p);
    return p == 1.0 ? Make(f, a.lin, a.nl) : Nonlinear(a, f);
  }
  friend HessianPattern atan2(const HessianPattern& y,
                              const HessianPattern& x) {
    return Nonlinear(y, x, std::atan2(y.v, x.v));
  }
  friend HessianPattern hypot(const HessianPattern& a,
                              const HessianPattern& b) {
    return Nonlinear(a, b, std::hypot(a.v, b.v));
  }
};

}  // namespace trajbench

namespace Eigen {
template <>
struct NumTraits<trajbench::HessianPattern> : NumTraits<double> {
  using Real = trajbench::HessianPattern;
  using NonInteger = trajbench::HessianPattern;
  using Nested = trajbench::HessianPattern;
  using Literal = double;
  enum {
    RequireInitialization = 1,
    ReadCost = 3,
    AddCost = 3,
    MulCost = 3,
  };
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<trajbench::HessianPattern, double, BinaryOp> {
  using ReturnType = trajbench::HessianPattern;
};
template <typename BinaryOp>
struct ScalarBinaryOpTraits<double, trajbench::HessianPattern, BinaryOp> {
  using ReturnType = trajbench::HessianPattern;
};
}  // namespace Eigen

#endif  // TRAJBENCH_HESSIAN_PATTERN_H_
