#include "trajbench/kkt.h"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <vector>

namespace trajbench {
namespace {

// Waechter and Biegler 2006, eq. (6): the threshold above which the
// average multiplier magnitude scales the dual and complementarity errors.
constexpr double kScaleMax = 100.0;

bool Finite(double bound) { return std::abs(bound) < kInfinity; }

}  // namespace

KktResiduals ComputeKkt(Nlp& nlp, const double* z, const Multipliers* given,
                        double active_tolerance) {
  KktResiduals k;
  const NlpDims d = nlp.dims();
  const int n = d.n, m = d.m;
  std::vector<double> zl(n), zu(n), gl(m), gu(m), grad(n), g(m), jac(d.nnz_jac);
  std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
  nlp.Bounds(zl.data(), zu.data(), gl.data(), gu.data());
  if (d.nnz_jac > 0) nlp.JacobianStructure(rows.data(), cols.data());
  if (nlp.EvalGradF(z, grad.data()) != EvalStatus::kOk ||
      (m > 0 && (nlp.EvalG(z, g.data()) != EvalStatus::kOk ||
                 nlp.EvalJacobian(z, jac.data()) != EvalStatus::kOk))) {
    k.error =
        std::string("evaluating the NLP at the point: ") + nlp.last_error();
    return k;
  }

  double primal = 0;
  for (int j = 0; j < n; ++j) {
    primal = std::max({primal, zl[j] - z[j], z[j] - zu[j]});
  }
  for (int i = 0; i < m; ++i) {
    primal = std::max({primal, gl[i] - g[i], g[i] - gu[i]});
  }
  k.primal = primal;

  auto near = [active_tolerance](double a, double b) {
    return std::abs(a - b) <= active_tolerance * std::max(1.0, std::abs(a));
  };
  std::vector<double> lambda(m, 0.0);
  // nu = z_upper - z_lower: the signed bound multiplier.
  std::vector<double> nu(n, 0.0);
  // Bound multipliers the stationarity residual defines (fixed variables;
  // with estimated multipliers, every variable at a bound).
  std::vector<char> absorbs(n, 0);
  double wrong_sign = 0;
  const bool use_given = given != nullptr && !given->empty() &&
                         static_cast<int>(given->constraints.size()) == m &&
                         static_cast<int>(given->lower.size()) == n &&
                         static_cast<int>(given->upper.size()) == n;
  if (use_given) {
    k.multipliers = "solver";
    lambda = given->constraints;
    for (int j = 0; j < n; ++j) {
      nu[j] = given->upper[j] - given->lower[j];
      wrong_sign = std::max({wrong_sign, -given->lower[j], -given->upper[j]});
      absorbs[j] = zl[j] == zu[j];
    }
  } else {
    k.multipliers = "least_squares";
    std::vector<int> active_of(m, -1), free_of(n, -1);
    int na = 0, nf = 0;
    for (int i = 0; i < m; ++i) {
      if (gl[i] == gu[i] || near(g[i], gl[i]) || near(g[i], gu[i])) {
        active_of[i] = na++;
      }
    }
    for (int j = 0; j < n; ++j) {
      absorbs[j] = zl[j] == zu[j] || near(z[j], zl[j]) || near(z[j], zu[j]);
      if (!absorbs[j]) free_of[j] = nf++;
    }
    if (na > 0 && nf > 0) {
      // A = J_{A,F}^T; min ||A lambda_A + grad_F||_2 by the normal
      // equations, lightly regularized for rank-deficient Jacobians, with
      // one step of iterative refinement.
      using Sparse = Eigen::SparseMatrix<double>;
      std::vector<Eigen::Triplet<double>> entries;
      for (int e = 0; e < d.nnz_jac; ++e) {
        const int r = active_of[rows[e]], c = free_of[cols[e]];
        if (r >= 0 && c >= 0) entries.emplace_back(c, r, jac[e]);
      }
      Sparse a(nf, na);
      a.setFromTriplets(entries.begin(), entries.end());
      Eigen::VectorXd b(nf);
      for (int j = 0; j < n; ++j) {
        if (free_of[j] >= 0) b[free_of[j]] = grad[j];
      }
      Sparse normal = a.transpose() * a;
      double diag = 1.0;
      for (int i = 0; i < na; ++i) diag = std::max(diag, normal.coeff(i, i));
      Sparse reg(na, na);
      reg.setIdentity();
      normal += (1e-12 * diag) * reg;
      Eigen::SimplicialLDLT<Sparse> ldlt(normal);
      if (ldlt.info() != Eigen::Success) {
        k.error = "the least-squares multipliers could not be factorized";
        return k;
      }
      Eigen::VectorXd est = ldlt.solve(-(a.transpose() * b));
      est -= ldlt.solve(a.transpose() * (a * est + b));
      for (int i = 0; i < m; ++i) {
        if (active_of[i] >= 0) lambda[i] = est[active_of[i]];
      }
    }
  }

  // r = grad f + J^T lambda + nu; the absorbing bound multipliers take the
  // components that remain.
  std::vector<double> r(grad);
  for (int e = 0; e < d.nnz_jac; ++e) r[cols[e]] += jac[e] * lambda[rows[e]];
  for (int j = 0; j < n; ++j) {
    if (absorbs[j]) nu[j] = -r[j];
    r[j] += nu[j];
  }
  double stationarity = 0;
  for (double v : r) stationarity = std::max(stationarity, std::abs(v));

  // Signs: a variable held at one bound only must be pushed against it; an
  // inequality without an upper (lower) side cannot have a positive
  // (negative) multiplier. Complementarity: multiplier times distance.
  double comp = 0, bound_l1 = 0;
  // One side of a two-sided quantity v in [lo, hi]: the multiplier pushing
  // against lo (lower) and against hi (upper).
  auto sides = [&](double v, double lo, double hi, double lower, double upper) {
    if (lo == hi) return;  // An equality: the sign is free.
    if (Finite(lo)) {
      comp = std::max(comp, std::abs(lower * (v - lo)));
    } else {
      wrong_sign = std::max(wrong_sign, lower);
    }
    if (Finite(hi)) {
      comp = std::max(comp, std::abs(upper * (hi - v)));
    } else {
      wrong_sign = std::max(wrong_sign, upper);
    }
  };
  for (int j = 0; j < n; ++j) {
    const bool own = use_given && !absorbs[j];
    const double lower = own ? given->lower[j] : std::max(-nu[j], 0.0);
    const double upper = own ? given->upper[j] : std::max(nu[j], 0.0);
    sides(z[j], zl[j], zu[j], lower, upper);
    bound_l1 += lower + upper;
  }
  double lambda_l1 = 0;
  for (int i = 0; i < m; ++i) {
    lambda_l1 += std::abs(lambda[i]);
    sides(g[i], gl[i], gu[i], std::max(-lambda[i], 0.0),
          std::max(lambda[i], 0.0));
  }
  k.scale_d = std::max(kScaleMax, (lambda_l1 + bound_l1) / std::max(1, m + n)) /
              kScaleMax;
  k.scale_c = std::max(kScaleMax, bound_l1 / std::max(1, n)) / kScaleMax;
  k.stationarity = std::max(stationarity, wrong_sign) / k.scale_d;
  k.complementarity = comp / k.scale_c;
  return k;
}

}  // namespace trajbench
