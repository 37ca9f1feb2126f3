#include "trajbench/derivative_check.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <sstream>

namespace trajbench {
namespace {

// See derivative_check.h: the rounding floor is sqrt(eps) |F_i| / h.
double ErrorMeasure(double exact, double fd, double value_scale, double h) {
  constexpr double kSqrtEps = 1.4901161193847656e-08;  // sqrt(2^-52).
  const double scale = std::max(
      {1.0, std::abs(exact), std::abs(fd), kSqrtEps * value_scale / h});
  return std::abs(exact - fd) / scale;
}

// Compares `exact` (rows x cols, row-major) with central differences of
// `eval` (which writes `rows` outputs for a point of `cols` entries). With
// `magnitudes`, eval writes 2 rows entries: the outputs, then for each the
// sum of the absolute values of the terms it is a sum of (its rounding
// error is at most eps times that, and a sum that cancels has a rounding
// error far above eps times its value); without, |F_i| stands for it.
DerivativeCheckReport CompareJacobian(
    const std::string& what, std::vector<double> z, int rows,
    const std::vector<double>& exact,
    const std::function<bool(const std::vector<double>&, double*)>& eval,
    const DerivativeCheckOptions& options, bool magnitudes = false) {
  DerivativeCheckReport r;
  const int cols = static_cast<int>(z.size());
  const int width = magnitudes ? 2 * rows : rows;
  std::vector<double> plus(width), minus(width), plus2(width), minus2(width);
  for (int j = 0; j < cols; ++j) {
    const double z0 = z[j];
    const double h = options.step * std::max(1.0, std::abs(z0));
    z[j] = z0 + h;
    bool ok = eval(z, plus.data());
    z[j] = z0 - h;
    ok = ok && eval(z, minus.data());
    // The same at 2h, for the truncation estimate below.
    z[j] = z0 + 2 * h;
    ok = ok && eval(z, plus2.data());
    z[j] = z0 - 2 * h;
    ok = ok && eval(z, minus2.data());
    z[j] = z0;
    if (!ok) {
      r.ok = false;
      r.failure = what + ": evaluation failed while differencing column " +
                  std::to_string(j);
      return r;
    }
    for (int i = 0; i < rows; ++i) {
      const int k = magnitudes ? rows + i : i;
      const double value_scale =
          std::max({std::abs(plus[k]), std::abs(minus[k]), std::abs(plus2[k]),
                    std::abs(minus2[k])});
      // Central differences D(h) = D + c h^2 + ..., so D(2h) - D(h) = 3 c
      // h^2: when that is far above the rounding of D(h) (about eps |F| /
      // h), truncation dominates and the Richardson extrapolation
      // (4 D(h) - D(2h)) / 3, exact to O(h^4), is the better estimate
      // (Ridders 1982's first tableau step; Press et al., Numerical
      // Recipes, 5.7). Otherwise D(h) is kept: extrapolating a
      // rounding-limited difference only amplifies its rounding.
      constexpr double kEps = 2.220446049250313e-16;
      const double d1 = (plus[i] - minus[i]) / (2 * h);
      const double d2 = (plus2[i] - minus2[i]) / (4 * h);
      const bool truncation =
          std::abs(d2 - d1) / 3 > 100 * kEps * value_scale / h;
      const double fd = truncation ? (4 * d1 - d2) / 3 : d1;
      const double a = exact[static_cast<size_t>(i) * cols + j];
      const double e = ErrorMeasure(a, fd, value_scale, h);
      ++r.entries_checked;
      if (e > r.max_error || std::isnan(e)) {
        r.max_error = std::isnan(e) ? INFINITY : e;
        std::ostringstream s;
        s.precision(12);
        s << what << "(" << i << ", " << j << "): exact " << a
          << ", central difference " << fd;
        r.worst = s.str();
      }
    }
  }
  r.ok = r.max_error <= options.tolerance;
  return r;
}

}  // namespace

void DerivativeCheckReport::Merge(const DerivativeCheckReport& other) {
  entries_checked += other.entries_checked;
  if (other.max_error > max_error) {
    max_error = other.max_error;
    worst = other.worst;
  }
  if (!other.failure.empty() && failure.empty()) failure = other.failure;
  ok = ok && other.ok;
}

std::string DerivativeCheckReport::Summary() const {
  std::ostringstream s;
  s << (ok ? "ok" : "FAILED") << ": " << entries_checked
    << " entries, max error " << max_error;
  if (!worst.empty()) s << " at " << worst;
  if (!failure.empty()) s << "; " << failure;
  return s.str();
}

DerivativeCheckReport CheckProblemDerivatives(
    const Problem& problem, double t, const std::vector<double>& x,
    const std::vector<double>& u, const std::vector<double>& mu, double w,
    const std::vector<double>& nu, const DerivativeCheckOptions& options) {
  const ProblemInfo& info = problem.info();
  const int nx = info.nx(), nc = info.num_path, nz = info.nz();
  std::vector<double> z(x);
  z.insert(z.end(), u.begin(), u.end());
  z.push_back(t);
  auto split = [&](const std::vector<double>& p, const double** xp,
                   const double** up, double* tp) {
    *xp = p.data();
    *up = p.data() + nx;
    *tp = p[nz - 1];
  };
  DerivativeCheckReport report;
  auto fail = [&](const std::string& what) {
    DerivativeCheckReport r;
    r.ok = false;
    r.failure = what + ": " + problem.last_error();
    report.Merge(r);
  };

  std::vector<double> f(nx), jac(nx * nz);
  if (problem.Dynamics(t, x.data(), u.data(), f.data(), jac.data()) !=
      EvalStatus::kOk) {
    fail("dynamics");
    return report;
  }
  report.Merge(CompareJacobian(
      "df/dz", z, nx, jac,
      [&](const std::vector<double>& p, double* out) {
        const double *xp, *up;
        double tp;
        split(p, &xp, &up, &tp);
        return problem.Dynamics(tp, xp, up, out, nullptr) == EvalStatus::kOk;
      },
      options));

  double l;
  std::vector<double> grad(nz);
  if (problem.RunningCost(t, x.data(), u.data(), &l, grad.data()) !=
      EvalStatus::kOk) {
    fail("running cost");
    return report;
  }
  report.Merge(CompareJacobian(
      "dL/dz", z, 1, grad,
      [&](const std::vector<double>& p, double* out) {
        const double *xp, *up;
        double tp;
        split(p, &xp, &up, &tp);
        return problem.RunningCost(tp, xp, up, out, nullptr) == EvalStatus::kOk;
      },
      options));

  if (nc > 0) {
    std::vector<double> c(nc), cj(nc * nz);
    if (problem.PathConstraints(t, x.data(), u.data(), c.data(), cj.data()) !=
        EvalStatus::kOk) {
      fail("path constraints");
      return report;
    }
    report.Merge(CompareJacobian(
        "dc/dz", z, nc, cj,
        [&](const std::vector<double>& p, double* out) {
          const double *xp, *up;
          double tp;
          split(p, &xp, &up, &tp);
          return problem.PathConstraints(tp, xp, up, out, nullptr) ==
                 EvalStatus::kOk;
        },
        options));
  }

  // The point Hessian against differences of the weighted gradient
  // mu^T df/dz + w dL/dz + nu^T dc/dz.
  std::vector<double> hess(nz * nz);
  if (problem.PointHessian(t, x.data(), u.data(), mu.data(), w,
                           nc > 0 ? nu.data() : nullptr,
                           hess.data()) != EvalStatus::kOk) {
    fail("point Hessian");
    return report;
  }
  report.Merge(CompareJacobian(
      "point Hessian", z, nz, hess,
      [&](const std::vector<double>& p, double* out) {
        const double *xp, *up;
        double tp;
        split(p, &xp, &up, &tp);
        std::vector<double> fv(nx), fj(nx * nz), g(nz), cv(nc), cj(nc * nz);
        double lv;
        if (problem.Dynamics(tp, xp, up, fv.data(), fj.data()) !=
                EvalStatus::kOk ||
            problem.RunningCost(tp, xp, up, &lv, g.data()) != EvalStatus::kOk) {
          return false;
        }
        if (nc > 0 && problem.PathConstraints(tp, xp, up, cv.data(),
                                              cj.data()) != EvalStatus::kOk) {
          return false;
        }
        for (int j = 0; j < nz; ++j) {
          double s = w * g[j], m = std::abs(w * g[j]);
          for (int r = 0; r < nx; ++r) {
            s += mu[r] * fj[r * nz + j];
            m += std::abs(mu[r] * fj[r * nz + j]);
          }
          for (int r = 0; r < nc; ++r) {
            s += nu[r] * cj[r * nz + j];
            m += std::abs(nu[r] * cj[r * nz + j]);
          }
          out[j] = s;
          out[nz + j] = m;
        }
        return true;
      },
      options, true));

  // Terminal cost at (x, t): gradient and Hessian.
  std::vector<double> zt(x);
  zt.push_back(t);
  double phi;
  std::vector<double> tg(nx + 1), th((nx + 1) * (nx + 1));
  if (problem.TerminalCost(t, x.data(), &phi, tg.data()) != EvalStatus::kOk ||
      problem.TerminalHessian(t, x.data(), 1.0, th.data()) != EvalStatus::kOk) {
    fail("terminal cost");
    return report;
  }
  report.Merge(CompareJacobian(
      "dPhi", zt, 1, tg,
      [&](const std::vector<double>& p, double* out) {
        return problem.TerminalCost(p[nx], p.data(), out, nullptr) ==
               EvalStatus::kOk;
      },
      options));
  report.Merge(CompareJacobian(
      "Phi Hessian", zt, nx + 1, th,
      [&](const std::vector<double>& p, double* out) {
        double v;
        return problem.TerminalCost(p[nx], p.data(), &v, out) ==
               EvalStatus::kOk;
      },
      options));
  return report;
}

DerivativeCheckReport CheckNlpDerivatives(
    Nlp& nlp, const std::vector<double>& z, double obj_factor,
    const std::vector<double>& lambda, const DerivativeCheckOptions& options) {
  const NlpDims d = nlp.dims();
  DerivativeCheckReport report;
  auto fail = [&](const std::string& what) {
    DerivativeCheckReport r;
    r.ok = false;
    r.failure = what + ": " + nlp.last_error();
    report.Merge(r);
  };
  std::vector<double> grad(d.n);
  if (nlp.EvalGradF(z.data(), grad.data()) != EvalStatus::kOk) {
    fail("grad f");
    return report;
  }
  report.Merge(CompareJacobian(
      "grad f", z, 1, grad,
      [&](const std::vector<double>& p, double* out) {
        return nlp.EvalF(p.data(), out) == EvalStatus::kOk;
      },
      options));

  // Scatter the triplets into a dense m x n matrix (duplicates summed).
  std::vector<int> rows(d.nnz_jac), cols(d.nnz_jac);
  std::vector<double> values(d.nnz_jac);
  nlp.JacobianStructure(rows.data(), cols.data());
  if (nlp.EvalJacobian(z.data(), values.data()) != EvalStatus::kOk) {
    fail("Jacobian");
    return report;
  }
  std::vector<double> dense(static_cast<size_t>(d.m) * d.n, 0.0);
  for (int k = 0; k < d.nnz_jac; ++k) {
    dense[static_cast<size_t>(rows[k]) * d.n + cols[k]] += values[k];
  }
  report.Merge(CompareJacobian(
      "Jacobian", z, d.m, dense,
      [&](const std::vector<double>& p, double* out) {
        return nlp.EvalG(p.data(), out) == EvalStatus::kOk;
      },
      options));

  if (!nlp.has_hessian()) return report;
  std::vector<int> hr(d.nnz_hess), hc(d.nnz_hess);
  std::vector<double> hv(d.nnz_hess);
  nlp.HessianStructure(hr.data(), hc.data());
  if (nlp.EvalHessian(z.data(), obj_factor, lambda.data(), hv.data()) !=
      EvalStatus::kOk) {
    fail("Hessian");
    return report;
  }
  std::vector<double> hdense(static_cast<size_t>(d.n) * d.n, 0.0);
  for (int k = 0; k < d.nnz_hess; ++k) {
    if (hr[k] < hc[k]) {
      DerivativeCheckReport r;
      r.ok = false;
      r.failure = "Hessian structure entry " + std::to_string(k) +
                  " is above the diagonal";
      report.Merge(r);
      return report;
    }
    hdense[static_cast<size_t>(hr[k]) * d.n + hc[k]] += hv[k];
    if (hr[k] != hc[k])
      hdense[static_cast<size_t>(hc[k]) * d.n + hr[k]] += hv[k];
  }
  std::vector<double> jv(d.nnz_jac);
  report.Merge(CompareJacobian(
      "Hessian", z, d.n, hdense,
      [&](const std::vector<double>& p, double* out) {
        if (nlp.EvalGradF(p.data(), out) != EvalStatus::kOk ||
            nlp.EvalJacobian(p.data(), jv.data()) != EvalStatus::kOk) {
          return false;
        }
        for (int j = 0; j < d.n; ++j) {
          out[j] *= obj_factor;
          out[d.n + j] = std::abs(out[j]);
        }
        for (int k = 0; k < d.nnz_jac; ++k) {
          out[cols[k]] += lambda[rows[k]] * jv[k];
          out[d.n + cols[k]] += std::abs(lambda[rows[k]] * jv[k]);
        }
        return true;
      },
      options, true));
  return report;
}

}  // namespace trajbench
