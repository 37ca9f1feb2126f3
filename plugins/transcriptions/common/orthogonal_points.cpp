#include "orthogonal_points.h"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "trajbench/lagrange.h"

namespace trajbench::collocation {
namespace {

// Newton's method on g from x0; g returns g(x) and g'(x).
template <class G>
double Newton(double x0, G g) {
  double x = x0;
  for (int it = 0; it < 100; ++it) {
    double v, d;
    g(x, &v, &d);
    const double step = v / d;
    x -= step;
    if (std::abs(step) <= 1e-16 * (1 + std::abs(x))) break;
  }
  return x;
}

}  // namespace

std::string_view SchemeName(Scheme s) {
  switch (s) {
    case Scheme::kGauss:
      return "gauss";
    case Scheme::kRadau:
      return "radau";
    case Scheme::kLobatto:
      return "lobatto";
  }
  return "unknown";
}

void Legendre(int n, double x, double* p, double* dp) {
  // (k + 1) P_{k+1} = (2k + 1) x P_k - k P_{k-1}, and
  // P'_{k+1} = P'_{k-1} + (2k + 1) P_k, which holds at x = +-1 too.
  double p0 = 1, p1 = x, d0 = 0, d1 = 1;
  if (n == 0) {
    *p = 1;
    *dp = 0;
    return;
  }
  for (int k = 1; k < n; ++k) {
    const double p2 = ((2 * k + 1) * x * p1 - k * p0) / (k + 1);
    const double d2 = d0 + (2 * k + 1) * p1;
    p0 = p1;
    p1 = p2;
    d0 = d1;
    d1 = d2;
  }
  *p = p1;
  *dp = d1;
}

OrthogonalPoints MakeOrthogonalPoints(Scheme scheme, int degree) {
  const int p = degree;
  if (p < 1 || p > 60 || (scheme == Scheme::kLobatto && p < 2)) {
    throw std::invalid_argument(
        "degree " + std::to_string(p) + " is out of range for " +
        std::string(SchemeName(scheme)) + " points (" +
        (scheme == Scheme::kLobatto ? "2" : "1") + " to 60)");
  }
  const double pi = std::numbers::pi;
  OrthogonalPoints o;
  o.scheme = scheme;
  o.degree = p;
  std::vector<double> nodes;  // The collocated points, increasing.
  switch (scheme) {
    case Scheme::kGauss:
      // The roots of P_p, from the Chebyshev-Gauss points; weights
      // 2 / ((1 - x^2) P_p'(x)^2) (Abramowitz and Stegun 25.4.29).
      for (int i = 0; i < p; ++i) {
        const double x = Newton(
            -std::cos((2 * i + 1) * pi / (2 * p)),
            [p](double x, double* v, double* d) { Legendre(p, x, v, d); });
        double v, d;
        Legendre(p, x, &v, &d);
        nodes.push_back(x);
        o.weights.push_back(2 / ((1 - x * x) * d * d));
      }
      o.support.push_back(-1);
      o.support.insert(o.support.end(), nodes.begin(), nodes.end());
      for (int i = 0; i < p; ++i) o.collocated.push_back(i + 1);
      break;
    case Scheme::kRadau:
      // -1 and the roots of P_{p-1} + P_p, from the Chebyshev-Gauss-Radau
      // points; weights 2 / p^2 at -1 and (1 - x) / (p^2 P_{p-1}(x)^2)
      // (Abramowitz and Stegun 25.4.31).
      nodes.push_back(-1);
      o.weights.push_back(2.0 / (p * p));
      for (int i = 1; i < p; ++i) {
        const double x = Newton(-std::cos(2 * pi * i / (2 * p - 1)),
                                [p](double x, double* v, double* d) {
                                  double a, da, b, db;
                                  Legendre(p - 1, x, &a, &da);
                                  Legendre(p, x, &b, &db);
                                  *v = a + b;
                                  *d = da + db;
                                });
        double a, da;
        Legendre(p - 1, x, &a, &da);
        nodes.push_back(x);
        o.weights.push_back((1 - x) / (p * p * a * a));
      }
      o.support = nodes;
      o.support.push_back(1);
      for (int i = 0; i < p; ++i) o.collocated.push_back(i);
      break;
    case Scheme::kLobatto:
      // +-1 and the roots of P_p', from the Chebyshev-Gauss-Lobatto points,
      // with P_p'' from Legendre's equation; weights 2 / (p (p + 1)
      // P_p(x)^2) (Abramowitz and Stegun 25.4.32).
      for (int i = 0; i <= p; ++i) {
        double x = -1;
        if (i == p) {
          x = 1;
        } else if (i > 0) {
          x = Newton(-std::cos(pi * i / p),
                     [p](double x, double* v, double* d) {
                       double q, dq;
                       Legendre(p, x, &q, &dq);
                       *v = dq;
                       *d = (2 * x * dq - p * (p + 1) * q) / (1 - x * x);
                     });
        }
        double q, dq;
        Legendre(p, x, &q, &dq);
        nodes.push_back(x);
        o.weights.push_back(2.0 / (p * (p + 1) * q * q));
      }
      o.support = nodes;
      for (int i = 0; i <= p; ++i) o.collocated.push_back(i);
      break;
  }
  const std::vector<double> d = DifferentiationMatrix(o.support);
  const size_t n = o.support.size();
  for (int i : o.collocated) {
    o.diff.insert(o.diff.end(), d.begin() + i * n, d.begin() + (i + 1) * n);
  }
  return o;
}

}  // namespace trajbench::collocation
