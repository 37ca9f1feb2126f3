// SecondOrder<n> (core/include/trajbench/second_order.h) against central
// differences, for every overloaded operation and function, including those
// no problem of the library uses yet: the gradient against differences of
// the value, the Hessian against differences of the gradient (relative
// 1e-6, as derivative_check.h measures). Inputs enter through different
// subsets of the three variables, so the structural masks (outer products
// over the inputs a scalar depends on) are exercised too.
#include "trajbench/second_order.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>
#include <vector>

namespace trajbench {
namespace {

using S = SecondOrder<3>;
using Fn = std::function<S(const S&, const S&, const S&)>;

S Eval(const Fn& f, const double* z) {
  return f(S::Variable(z[0], 0), S::Variable(z[1], 1), S::Variable(z[2], 2));
}

double Error(double exact, double fd) {
  return std::abs(exact - fd) / std::max(1.0, std::abs(fd));
}

void Check(const std::string& name, const Fn& f) {
  const double z0[3] = {0.31, -0.47, 0.62};
  const S at = Eval(f, z0);
  for (int j = 0; j < 3; ++j) {
    const double h = 1e-6;
    double zp[3] = {z0[0], z0[1], z0[2]}, zm[3] = {z0[0], z0[1], z0[2]};
    zp[j] += h;
    zm[j] -= h;
    const S p = Eval(f, zp), m = Eval(f, zm);
    EXPECT_LT(Error(at.g[j], (p.v - m.v) / (2 * h)), 1e-6)
        << name << ": d/dz" << j;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(Error(at.Hessian(i, j), (p.g[i] - m.g[i]) / (2 * h)), 1e-6)
          << name << ": d2/dz" << i << "dz" << j;
    }
  }
  // Entries outside the inputs the result depends on are zero.
  for (int i = 0; i < 3; ++i) {
    if ((at.m >> i) & 1) continue;
    EXPECT_EQ(at.g[i], 0.0) << name;
    for (int j = 0; j < 3; ++j) EXPECT_EQ(at.Hessian(i, j), 0.0) << name;
  }
}

TEST(SecondOrder, ArithmeticMatchesCentralDifferences) {
  Check("a*b", [](const S& a, const S& b, const S&) { return a * b; });
  Check("a*b*c", [](const S& a, const S& b, const S& c) { return a * b * c; });
  Check("a/b", [](const S& a, const S& b, const S&) { return a / b; });
  Check("2/c", [](const S&, const S&, const S& c) { return 2.0 / c; });
  Check("c/2+1-a",
        [](const S& a, const S&, const S& c) { return c / 2.0 + 1.0 - a; });
  Check("3-a*a", [](const S& a, const S&, const S&) { return 3.0 - a * a; });
  Check("-(a*c)+b",
        [](const S& a, const S& b, const S& c) { return -(a * c) + b; });
  Check("compound", [](const S& a, const S& b, const S& c) {
    S s = a;
    s *= b;
    s += c * c;
    s -= 0.5 * a;
    s /= c;
    s *= 2.0;
    s /= 3.0;
    s += 1.0;
    s -= b;
    return s;
  });
  // A constant factor takes the shortcut of the product.
  Check("const*b", [](const S&, const S& b, const S&) { return S(2.5) * b; });
}

TEST(SecondOrder, FunctionsMatchCentralDifferences) {
  // Arguments that depend on two or three inputs nonlinearly.
  auto arg = [](const S& a, const S& b, const S& c) {
    return 0.2 + 0.5 * a * b + 0.3 * c;
  };
  const std::vector<std::pair<std::string, std::function<S(const S&)>>> unary =
      {{"sin", [](const S& x) { return sin(x); }},
       {"cos", [](const S& x) { return cos(x); }},
       {"tan", [](const S& x) { return tan(x); }},
       {"exp", [](const S& x) { return exp(x); }},
       {"log", [](const S& x) { return log(x); }},
       {"sqrt", [](const S& x) { return sqrt(x); }},
       {"tanh", [](const S& x) { return tanh(x); }},
       {"sinh", [](const S& x) { return sinh(x); }},
       {"cosh", [](const S& x) { return cosh(x); }},
       {"atan", [](const S& x) { return atan(x); }},
       {"asin", [](const S& x) { return asin(x); }},
       {"acos", [](const S& x) { return acos(x); }},
       {"abs", [](const S& x) { return abs(x - 1.0); }},
       {"fabs", [](const S& x) { return fabs(x); }},
       {"pow", [](const S& x) { return pow(x, 2.5); }}};
  for (const auto& [name, phi] : unary) {
    Check(name, [&](const S& a, const S& b, const S& c) {
      return phi(arg(a, b, c));
    });
  }
  Check("atan2", [&](const S& a, const S& b, const S& c) {
    return atan2(a * c + 0.1, b - c);
  });
  Check("hypot", [&](const S& a, const S& b, const S& c) {
    return hypot(a * b, c + 0.2);
  });
  // Functions of disjoint inputs, multiplied: cross terms only.
  Check("sin(a)*exp(c)",
        [](const S& a, const S&, const S& c) { return sin(a) * exp(c); });
}

}  // namespace
}  // namespace trajbench
