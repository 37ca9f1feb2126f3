// The points, weights and differentiation matrices of orthogonal
// collocation against tabulated values (Abramowitz and Stegun 1964, table
// 25.4 for Gauss; 25.4.31 and 25.4.32 in closed form for the small Radau and
// Lobatto sets), the quadratures' degrees of exactness, and the
// differentiation matrices' exactness on polynomials of the scheme's
// degree; the barycentric Lagrange basis on and off its nodes.
#include "plugins/transcriptions/common/orthogonal_points.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>
#include <stdexcept>

#include "trajbench/lagrange.h"

namespace trajbench::collocation {
namespace {

std::vector<double> Collocated(const OrthogonalPoints& o) {
  std::vector<double> x;
  for (int i : o.collocated) x.push_back(o.support[i]);
  return x;
}

void ExpectPoints(const OrthogonalPoints& o, const std::vector<double>& x,
                  const std::vector<double>& w) {
  const std::vector<double> c = Collocated(o);
  ASSERT_EQ(c.size(), x.size());
  ASSERT_EQ(o.weights.size(), w.size());
  for (size_t i = 0; i < x.size(); ++i) {
    // A few units in the last place.
    EXPECT_NEAR(c[i], x[i], 2e-15) << "point " << i;
    EXPECT_NEAR(o.weights[i], w[i], 2e-15) << "weight " << i;
  }
}

TEST(OrthogonalPoints, GaussAgainstTheTable) {
  // Abramowitz and Stegun, table 25.4 (n = 3 and n = 5).
  ExpectPoints(MakeOrthogonalPoints(Scheme::kGauss, 3),
               {-0.774596669241483377, 0, 0.774596669241483377},
               {5.0 / 9, 8.0 / 9, 5.0 / 9});
  ExpectPoints(
      MakeOrthogonalPoints(Scheme::kGauss, 5),
      {-0.906179845938663993, -0.538469310105683091, 0, 0.538469310105683091,
       0.906179845938663993},
      {0.236926885056189088, 0.478628670499366468, 0.568888888888888889,
       0.478628670499366468, 0.236926885056189088});
  const OrthogonalPoints o = MakeOrthogonalPoints(Scheme::kGauss, 3);
  EXPECT_EQ(o.support.front(), -1.0);  // The interval's start, not collocated.
  EXPECT_EQ(o.support.size(), 4u);
}

TEST(OrthogonalPoints, RadauAgainstClosedForms) {
  // Three points: -1 and the other roots of P_2 + P_3 = (x + 1)(5x^2 - 2x -
  // 1) / 2, (1 -+ sqrt(6)) / 5, with weights 2/9 and (16 +- sqrt(6)) / 18.
  const double r6 = std::sqrt(6.0);
  ExpectPoints(MakeOrthogonalPoints(Scheme::kRadau, 3),
               {-1, (1 - r6) / 5, (1 + r6) / 5},
               {2.0 / 9, (16 + r6) / 18, (16 - r6) / 18});
  const OrthogonalPoints o = MakeOrthogonalPoints(Scheme::kRadau, 3);
  EXPECT_EQ(o.support.back(), 1.0);  // The interval's end, not collocated.
  EXPECT_EQ(o.collocated, (std::vector<int>{0, 1, 2}));
}

TEST(OrthogonalPoints, LobattoAgainstClosedForms) {
  // Degree 3: +-1, +-1/sqrt(5), weights 1/6, 5/6. Degree 4: 0,
  // +-sqrt(3/7), +-1, weights 32/45, 49/90, 1/10.
  const double a = 1 / std::sqrt(5.0), b = std::sqrt(3.0 / 7);
  ExpectPoints(MakeOrthogonalPoints(Scheme::kLobatto, 3), {-1, -a, a, 1},
               {1.0 / 6, 5.0 / 6, 5.0 / 6, 1.0 / 6});
  ExpectPoints(MakeOrthogonalPoints(Scheme::kLobatto, 4), {-1, -b, 0, b, 1},
               {0.1, 49.0 / 90, 32.0 / 45, 49.0 / 90, 0.1});
}

// The quadrature integrates x^m over [-1, 1] exactly for m up to 2n - 1
// (Gauss, n points), 2n - 2 (Radau), 2n - 3 (Lobatto), and not x^(m+1).
TEST(OrthogonalPoints, QuadratureExactnessUpToTheSchemesDegree) {
  for (Scheme s : {Scheme::kGauss, Scheme::kRadau, Scheme::kLobatto}) {
    for (int p : {2, 5, 10, 20, 40}) {
      const OrthogonalPoints o = MakeOrthogonalPoints(s, p);
      const std::vector<double> x = Collocated(o);
      const int n = static_cast<int>(x.size());
      const int exact = s == Scheme::kGauss   ? 2 * n - 1
                        : s == Scheme::kRadau ? 2 * n - 2
                                              : 2 * n - 3;
      for (int m = 0; m <= exact + 1; ++m) {
        double q = 0;
        for (int i = 0; i < n; ++i) q += o.weights[i] * std::pow(x[i], m);
        const double truth = m % 2 == 0 ? 2.0 / (m + 1) : 0.0;
        if (m <= exact) {
          EXPECT_NEAR(q, truth, 2e-14)
              << SchemeName(s) << " p=" << p << " x^" << m;
        } else if (p <= 5) {
          // The next power is not exact (its error, about pi / 4^n, is
          // below rounding for large n).
          EXPECT_GT(std::abs(q - truth), 1e-6)
              << SchemeName(s) << " p=" << p << " x^" << m;
        }
      }
    }
  }
}

// D applied to the values of a polynomial of degree <= p at the support
// points gives its derivative at the collocated points.
TEST(OrthogonalPoints, DifferentiationIsExactOnPolynomialsOfTheDegree) {
  for (Scheme s : {Scheme::kGauss, Scheme::kRadau, Scheme::kLobatto}) {
    for (int p : {2, 4, 8, 16, 20}) {
      const OrthogonalPoints o = MakeOrthogonalPoints(s, p);
      const int n = static_cast<int>(o.support.size());
      ASSERT_EQ(n, p + 1);
      for (int m : {0, 1, p - 1, p}) {
        for (size_t i = 0; i < o.collocated.size(); ++i) {
          double d = 0;
          for (int j = 0; j < n; ++j) {
            d += o.diff[i * n + j] * std::pow(o.support[j], m);
          }
          const double x = o.support[o.collocated[i]];
          const double truth = m == 0 ? 0 : m * std::pow(x, m - 1);
          // D's entries grow as p^2: rounding of p^2 eps.
          EXPECT_NEAR(d, truth, 1e-13 * (1 + p * p))
              << SchemeName(s) << " p=" << p << " x^" << m << " at " << x;
        }
      }
    }
  }
}

TEST(OrthogonalPoints, DegreesOutOfRangeAreRejected) {
  EXPECT_THROW(MakeOrthogonalPoints(Scheme::kRadau, 0), std::invalid_argument);
  EXPECT_THROW(MakeOrthogonalPoints(Scheme::kGauss, 61), std::invalid_argument);
  try {
    MakeOrthogonalPoints(Scheme::kLobatto, 1);
    FAIL() << "Lobatto of degree 1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(),
                 "degree 1 is out of range for lobatto points (2 to 60)");
  }
}

TEST(Lagrange, BasisOnAndOffTheNodes) {
  const std::vector<double> x = {-1, -0.3, 0.2, 1};
  std::vector<double> w(4);
  BarycentricWeights(x.data(), 4, w.data());
  std::vector<double> l(4), dl(4);
  // At a node: the unit vector.
  LagrangeBasis(x.data(), w.data(), 4, 0.2, l.data(), dl.data());
  EXPECT_EQ(l, (std::vector<double>{0, 0, 1, 0}));
  // Off the nodes, and a hair from one: a cubic reproduced with its slope.
  auto f = [](double t) { return 2 * t * t * t - t + 0.5; };
  auto df = [](double t) { return 6 * t * t - 1; };
  for (double y : {0.7, 0.2 + 1e-13, -0.99, 1.5}) {
    LagrangeBasis(x.data(), w.data(), 4, y, l.data(), dl.data());
    double v = 0, d = 0;
    for (int j = 0; j < 4; ++j) {
      v += l[j] * f(x[j]);
      d += dl[j] * f(x[j]);
    }
    EXPECT_NEAR(v, f(y), 1e-13) << y;
    EXPECT_NEAR(d, df(y), 1e-12) << y;
    EXPECT_NEAR(std::accumulate(l.begin(), l.end(), 0.0), 1.0, 1e-14);
  }
}

}  // namespace
}  // namespace trajbench::collocation
