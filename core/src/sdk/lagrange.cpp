#include "trajbench/lagrange.h"

#include <cstddef>

namespace trajbench {

void BarycentricWeights(const double* x, int n, double* w) {
  for (int j = 0; j < n; ++j) {
    double p = 1;
    for (int k = 0; k < n; ++k) {
      if (k != j) p *= x[j] - x[k];
    }
    w[j] = 1 / p;
  }
}

void LagrangeBasis(const double* x, const double* w, int n, double y, double* l,
                   double* dl) {
  for (int m = 0; m < n; ++m) {
    if (y != x[m]) continue;
    // At a node: l = e_m, and l_j'(x_m) is row m of the differentiation
    // matrix (Berrut and Trefethen, eq. 9.4).
    for (int j = 0; j < n; ++j) l[j] = j == m ? 1.0 : 0.0;
    if (dl != nullptr) {
      double diag = 0;
      for (int j = 0; j < n; ++j) {
        if (j == m) continue;
        dl[j] = w[j] / w[m] / (x[m] - x[j]);
        diag -= dl[j];
      }
      dl[m] = diag;
    }
    return;
  }
  // Off the nodes, products and sums with no cancellation: l_j(y) =
  // w_j prod_{k != j} (y - x_k) and l_j'(y) = l_j(y) sum_{k != j}
  // 1 / (y - x_k), accurate however close y comes to a node (the first
  // barycentric formula divides 0 by 0 there).
  for (int j = 0; j < n; ++j) {
    double p = w[j], s = 0;
    for (int k = 0; k < n; ++k) {
      if (k == j) continue;
      p *= y - x[k];
      s += 1.0 / (y - x[k]);
    }
    l[j] = p;
    if (dl != nullptr) dl[j] = p * s;
  }
}

std::vector<double> DifferentiationMatrix(const std::vector<double>& x) {
  const int n = static_cast<int>(x.size());
  std::vector<double> w(n);
  BarycentricWeights(x.data(), n, w.data());
  std::vector<double> d(static_cast<size_t>(n) * n);
  std::vector<double> l(n);
  for (int i = 0; i < n; ++i) {
    LagrangeBasis(x.data(), w.data(), n, x[i], l.data(), &d[i * n]);
  }
  return d;
}

}  // namespace trajbench
