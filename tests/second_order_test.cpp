// SecondOrder<n> (core/include/trajbench/second_order.h) against central
// differences, for every overloaded operation and function, including those
// no problem of the library uses yet: the gradient against differences of
// the value, the Hessian against differences of the gradient (relative
// 1e-6, as derivative_check.h measures). Inputs enter through different
// subsets of the three variables, so the structural masks are exercised
// too; twice, as SecondOrder<3> and as three inputs of SecondOrder<9> (six
// inputs that nothing depends on).
//
// The structural sets on the same expressions: an input is in the
// nonlinear set exactly when the Hessian's row of that input is nonzero,
// and in the dependency set exactly when its gradient entry is (at a point
// where no derivative vanishes by accident), whether the inputs are seeded,
// passive (not seeded) or some of each.
#include "trajbench/second_order.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <string>
#include <type_traits>
#include <vector>

namespace trajbench {
namespace {

// A SecondOrder<n> whose three test inputs are z_{index[0..2]}.
template <int n, int i0, int i1, int i2>
struct Layout {
  using S = SecondOrder<n>;
  static constexpr int kN = n;
  static constexpr std::array<int, 3> kIndex = {i0, i1, i2};
};
using Dense = Layout<3, 0, 1, 2>;   // Every input a test input.
using Sparse = Layout<9, 1, 4, 8>;  // Three of nine.

double Error(double exact, double fd) {
  return std::abs(exact - fd) / std::max(1.0, std::abs(fd));
}

template <class L, class F>
typename L::S Eval(F&& f, const double* z) {
  using S = typename L::S;
  return f(S::Variable(z[0], L::kIndex[0]), S::Variable(z[1], L::kIndex[1]),
           S::Variable(z[2], L::kIndex[2]));
}

template <class L, class F>
void CheckType(const std::string& name, F&& f) {
  using S = typename L::S;
  const double z0[3] = {0.31, -0.47, 0.62};
  const S at = Eval<L>(f, z0);
  const auto& k = L::kIndex;
  for (int j = 0; j < 3; ++j) {
    const double h = 1e-6;
    double zp[3] = {z0[0], z0[1], z0[2]}, zm[3] = {z0[0], z0[1], z0[2]};
    zp[j] += h;
    zm[j] -= h;
    const S p = Eval<L>(f, zp), m = Eval<L>(f, zm);
    EXPECT_LT(Error(at.g[k[j]], (p.v - m.v) / (2 * h)), 1e-6)
        << name << ": d/dz" << j;
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(
          Error(at.Hessian(k[i], k[j]), (p.g[k[i]] - m.g[k[i]]) / (2 * h)),
          1e-6)
          << name << ": d2/dz" << i << "dz" << j;
    }
  }
  // Entries outside the inputs the result depends on are zero (and those of
  // inputs that are not test inputs at all).
  for (int i = 0; i < L::kN; ++i) {
    if ((at.m >> i) & 1) continue;
    EXPECT_EQ(at.g[i], 0.0) << name;
    for (int j = 0; j < L::kN; ++j) {
      EXPECT_EQ(at.Hessian(i, j), 0.0) << name;
    }
  }
}

// The structural sets against the nonzero rows of the Hessian, with the
// three inputs seeded, all passive, and only input `seeded` seeded (in a
// SecondOrder<1>, as the compressed point Hessians enter the inputs they
// skip).
template <class F>
void CheckPattern(const std::string& name, F&& f) {
  const double z0[3] = {0.31, -0.47, 0.62};
  const Dense::S at = Eval<Dense>(f, z0);
  using P = SecondOrder<1>;
  std::vector<P> evaluations = {
      f(P::Passive(z0[0], 0), P::Passive(z0[1], 1), P::Passive(z0[2], 2))};
  for (int seeded = 0; seeded < 3; ++seeded) {
    auto input = [&](int j) {
      return j == seeded ? P::Variable(z0[j], 0, j) : P::Passive(z0[j], j);
    };
    evaluations.push_back(f(input(0), input(1), input(2)));
  }
  for (int i = 0; i < 3; ++i) {
    bool row = false;
    for (int j = 0; j < 3; ++j) row |= at.Hessian(i, j) != 0.0;
    EXPECT_EQ(((at.nl >> i) & 1) != 0, row) << name << ": input " << i;
    for (size_t e = 0; e < evaluations.size(); ++e) {
      const P& pat = evaluations[e];
      EXPECT_EQ(((pat.nl >> i) & 1) != 0, row)
          << name << ": input " << i << ", evaluation " << e;
      EXPECT_EQ(((pat.lin >> i) & 1) != 0, at.g[i] != 0.0)
          << name << ": input " << i << ", evaluation " << e;
    }
  }
  for (const P& pat : evaluations) {
    EXPECT_DOUBLE_EQ(pat.value(), at.value()) << name;
  }
}

template <class F>
void Check(const std::string& name, F&& f) {
  CheckType<Dense>(name, f);
  CheckType<Sparse>(name, f);
  CheckPattern(name, f);
}

TEST(SecondOrder, ArithmeticMatchesCentralDifferences) {
  Check("a*b", [](const auto& a, const auto& b, const auto&) { return a * b; });
  Check("a*b*c",
        [](const auto& a, const auto& b, const auto& c) { return a * b * c; });
  Check("a/b", [](const auto& a, const auto& b, const auto&) { return a / b; });
  Check("2/c", [](const auto&, const auto&, const auto& c) { return 2.0 / c; });
  Check("c/2+1-a", [](const auto& a, const auto&, const auto& c) {
    return c / 2.0 + 1.0 - a;
  });
  Check("3-a*a",
        [](const auto& a, const auto&, const auto&) { return 3.0 - a * a; });
  Check("-(a*c)+b", [](const auto& a, const auto& b, const auto& c) {
    return -(a * c) + b;
  });
  // Subtracting a term nonlinear in inputs the left side lacks (the sets
  // of -= and of binary minus).
  Check("a-b*c", [](const auto& a, const auto& b, const auto& c) {
    auto s = a;
    s -= b * c;
    return s - c * c;
  });
  Check("compound", [](const auto& a, const auto& b, const auto& c) {
    auto s = a;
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
  Check("const*b", [](const auto&, const auto& b, const auto&) {
    using T = std::decay_t<decltype(b)>;
    return T(2.5) * b;
  });
}

// phi(x) by name, for any of the scalar types.
template <class T>
T Unary(const std::string& name, const T& x) {
  if (name == "sin") return sin(x);
  if (name == "cos") return cos(x);
  if (name == "tan") return tan(x);
  if (name == "exp") return exp(x);
  if (name == "log") return log(x);
  if (name == "sqrt") return sqrt(x);
  if (name == "tanh") return tanh(x);
  if (name == "sinh") return sinh(x);
  if (name == "cosh") return cosh(x);
  if (name == "atan") return atan(x);
  if (name == "asin") return asin(x);
  if (name == "acos") return acos(x);
  if (name == "abs") return abs(x - 1.0);
  if (name == "fabs") return fabs(x);
  return pow(x, 2.5);
}

TEST(SecondOrder, FunctionsMatchCentralDifferences) {
  // Arguments that depend on two or three inputs nonlinearly.
  auto arg = [](const auto& a, const auto& b, const auto& c) {
    return 0.2 + 0.5 * a * b + 0.3 * c;
  };
  for (const std::string name :
       {"sin", "cos", "tan", "exp", "log", "sqrt", "tanh", "sinh", "cosh",
        "atan", "asin", "acos", "abs", "fabs", "pow"}) {
    Check(name, [&](const auto& a, const auto& b, const auto& c) {
      return Unary(name, arg(a, b, c));
    });
  }
  Check("atan2", [&](const auto& a, const auto& b, const auto& c) {
    return atan2(a * c + 0.1, b - c);
  });
  Check("hypot", [&](const auto& a, const auto& b, const auto& c) {
    return hypot(a * b, c + 0.2);
  });
  // Functions of disjoint inputs, multiplied: cross terms only.
  Check("sin(a)*exp(c)", [](const auto& a, const auto&, const auto& c) {
    return sin(a) * exp(c);
  });
  // Piecewise linear of a linear argument: no second derivatives at all.
  Check("abs(a-2b)", [](const auto& a, const auto& b, const auto&) {
    return abs(a - 2.0 * b);
  });
  // pow(u, 1) is u.
  Check("pow(a*b+c,1)", [](const auto& a, const auto& b, const auto& c) {
    return pow(a * b + c, 1.0);
  });
}

// A function of a constant whose second derivative is infinite there
// (pow(0, 1.5)) contributes nothing, in the dense triangle of n <= 4 as in
// the masked one.
template <int n>
void CheckConstantFunction() {
  using S = SecondOrder<n>;
  const S a = S::Variable(0.4, 0), b = S::Variable(-0.7, n - 1);
  const S s = pow(S(0.0), 1.5) + a * b;
  for (int i = 0; i < n; ++i) {
    EXPECT_TRUE(std::isfinite(s.g[i])) << "n = " << n << ", d/dz" << i;
    for (int j = 0; j < n; ++j) {
      EXPECT_TRUE(std::isfinite(s.Hessian(i, j)))
          << "n = " << n << ", d2/dz" << i << "dz" << j;
    }
  }
  EXPECT_EQ(s.Hessian(n - 1, 0), 1.0);
}

TEST(SecondOrder, AConstantArgumentAddsNoDerivatives) {
  CheckConstantFunction<3>();
  CheckConstantFunction<9>();
}

}  // namespace
}  // namespace trajbench
