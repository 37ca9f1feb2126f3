#include "block_kkt.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace trajbench::solvers {

DenseLdlt::DenseLdlt(int capacity)
    : work_(capacity, capacity),
      l_(capacity, capacity),
      diag_(capacity),
      offdiag_(capacity),
      swap_(capacity),
      step_(capacity) {}

void DenseLdlt::Factorize(const Eigen::Ref<const Eigen::MatrixXd>& a,
                          double zero_tolerance) {
  n_ = static_cast<int>(a.rows());
  const int n = n_;
  // Resizing to the same size allocates nothing.
  work_.resize(n, n);
  l_.resize(n, n);
  diag_.resize(n);
  offdiag_.resize(n);
  swap_.resize(n);
  step_.resize(n);
  // Each row's largest entry: a pivot is zero relative to its own row's
  // scale (a KKT matrix's rows differ by orders of magnitude).
  scale_.setZero(n);
  for (int j = 0; j < n; ++j) {
    for (int i = j; i < n; ++i) {
      work_(i, j) = work_(j, i) = a(i, j);
      scale_[i] = std::max(scale_[i], std::abs(a(i, j)));
      scale_[j] = std::max(scale_[j], std::abs(a(i, j)));
    }
  }
  l_.setIdentity();
  offdiag_.setZero();
  std::fill(step_.begin(), step_.end(), 0);
  inertia_ = Inertia{};
  // Bunch and Kaufman's pivot choice (Golub and Van Loan, alg. 4.4.4).
  const double alpha = (1 + std::sqrt(17.0)) / 8;
  auto& w = work_;
  int k = 0;
  while (k < n) {
    const double absakk = std::abs(w(k, k));
    double colmax = 0;
    int imax = k;
    for (int i = k + 1; i < n; ++i) {
      if (std::abs(w(i, k)) > colmax) {
        colmax = std::abs(w(i, k));
        imax = i;
      }
    }
    if (std::max(absakk, colmax) <= zero_tolerance * scale_[k]) {
      // A zero column: a zero pivot, nothing to eliminate.
      swap_[k] = k;
      step_[k] = 1;
      diag_[k] = w(k, k);
      ++inertia_.zero;
      ++k;
      continue;
    }
    int kp = k, kstep = 1;
    if (absakk < alpha * colmax) {
      double rowmax = 0;
      for (int j = k; j < n; ++j) {
        if (j != imax) rowmax = std::max(rowmax, std::abs(w(imax, j)));
      }
      if (absakk * rowmax >= alpha * colmax * colmax) {
        kp = k;
      } else if (std::abs(w(imax, imax)) >= alpha * rowmax) {
        kp = imax;
      } else {
        kp = imax;
        kstep = 2;
      }
    }
    const int kk = k + kstep - 1;
    swap_[k] = k;
    swap_[kk] = kp;
    if (kp != kk) {
      w.row(kk).swap(w.row(kp));
      w.col(kk).swap(w.col(kp));
      for (int j = 0; j < k; ++j) std::swap(l_(kk, j), l_(kp, j));
      std::swap(scale_[kk], scale_[kp]);
    }
    if (kstep == 1) {
      const double d = w(k, k);
      diag_[k] = d;
      step_[k] = 1;
      if (std::abs(d) <= zero_tolerance * scale_[k]) {
        ++inertia_.zero;
      } else if (d > 0) {
        ++inertia_.positive;
      } else {
        ++inertia_.negative;
      }
      for (int i = k + 1; i < n; ++i) l_(i, k) = w(i, k) / d;
      for (int j = k + 1; j < n; ++j) {
        for (int i = k + 1; i < n; ++i) w(i, j) -= l_(i, k) * w(j, k);
      }
    } else {
      const double d11 = w(k, k), d21 = w(k + 1, k), d22 = w(k + 1, k + 1);
      const double det = d11 * d22 - d21 * d21;
      diag_[k] = d11;
      diag_[k + 1] = d22;
      offdiag_[k] = d21;
      step_[k] = 2;
      // The 2 x 2 block's eigenvalues: of opposite signs when det < 0,
      // which Bunch and Kaufman's choice gives.
      if (det < 0) {
        ++inertia_.positive;
        ++inertia_.negative;
      } else if (std::abs(det) <=
                 zero_tolerance * zero_tolerance * scale_[k] * scale_[k + 1]) {
        ++inertia_.zero;
        ++(d11 + d22 > 0 ? inertia_.positive : inertia_.negative);
      } else {
        inertia_.positive += d11 + d22 > 0 ? 2 : 0;
        inertia_.negative += d11 + d22 > 0 ? 0 : 2;
      }
      for (int i = k + 2; i < n; ++i) {
        const double a1 = w(i, k), a2 = w(i, k + 1);
        l_(i, k) = (d22 * a1 - d21 * a2) / det;
        l_(i, k + 1) = (d11 * a2 - d21 * a1) / det;
      }
      for (int j = k + 2; j < n; ++j) {
        for (int i = k + 2; i < n; ++i) {
          w(i, j) -= l_(i, k) * w(j, k) + l_(i, k + 1) * w(j, k + 1);
        }
      }
    }
    k += kstep;
  }
}

void DenseLdlt::Solve(Eigen::Ref<Eigen::MatrixXd> b) const {
  const int n = n_;
  for (int i = 0; i < n; ++i) {
    if (swap_[i] != i) b.row(i).swap(b.row(swap_[i]));
  }
  l_.topLeftCorner(n, n).triangularView<Eigen::UnitLower>().solveInPlace(b);
  for (int k = 0; k < n;) {
    if (step_[k] == 2) {
      const double d11 = diag_[k], d21 = offdiag_[k], d22 = diag_[k + 1];
      const double det = d11 * d22 - d21 * d21;
      for (int c = 0; c < b.cols(); ++c) {
        const double b1 = b(k, c), b2 = b(k + 1, c);
        b(k, c) = (d22 * b1 - d21 * b2) / det;
        b(k + 1, c) = (d11 * b2 - d21 * b1) / det;
      }
      k += 2;
    } else {
      b.row(k) /= diag_[k];
      k += 1;
    }
  }
  l_.topLeftCorner(n, n)
      .triangularView<Eigen::UnitLower>()
      .transpose()
      .solveInPlace(b);
  for (int i = n - 1; i >= 0; --i) {
    if (swap_[i] != i) b.row(i).swap(b.row(swap_[i]));
  }
}

BlockKkt::BlockKkt(const StageView& view, const NlpDims& dims,
                   const int* jac_rows, const int* jac_cols,
                   const int* hess_rows, const int* hess_cols)
    : n_(dims.n), m_(dims.m) {
  const int S = static_cast<int>(view.var_begin.size()) - 1;
  if (S < 1 || static_cast<int>(view.row_begin.size()) != S + 1) {
    throw std::invalid_argument("BlockKkt: a stage view without stages");
  }
  border_ = n_ - view.var_begin[S];
  size_.resize(S);
  var_place_.resize(n_);
  row_place_.resize(m_);
  // A row goes with the last stage whose variables it touches (the stage
  // view puts it with the first): a defect row x_{k+1} - F(x_k, u_k) then
  // sits with x_{k+1}, its identity block, and every stage's own rows have
  // full rank in its own variables, as in a Riccati recursion, so that the
  // elimination meets no small pivots of a stage's rows.
  std::vector<int> row_stage(m_, -1);
  auto stage_of = [&](int j) {
    return static_cast<int>(std::upper_bound(view.var_begin.begin(),
                                             view.var_begin.end(), j) -
                            view.var_begin.begin()) -
           1;
  };
  for (int e = 0; e < dims.nnz_jac; ++e) {
    const int k = stage_of(jac_cols[e]);
    if (k < S) row_stage[jac_rows[e]] = std::max(row_stage[jac_rows[e]], k);
  }
  std::vector<int> rows_in(S, 0);
  for (int r = 0; r < m_; ++r) {
    if (row_stage[r] < 0) row_stage[r] = S - 1;  // Border variables only.
    ++rows_in[row_stage[r]];
  }
  std::vector<int> next_row(S, 0);
  for (int k = 0; k < S; ++k) {
    const int nv = view.var_begin[k + 1] - view.var_begin[k];
    size_[k] = nv + rows_in[k];
    next_row[k] = nv;
    for (int j = view.var_begin[k]; j < view.var_begin[k + 1]; ++j) {
      var_place_[j] = {k, j - view.var_begin[k]};
    }
  }
  for (int r = 0; r < m_; ++r) {
    row_place_[r] = {row_stage[r], next_row[row_stage[r]]++};
  }
  for (int j = view.var_begin[S]; j < n_; ++j) {
    var_place_[j] = {S, j - view.var_begin[S]};
  }
  diag_.resize(S);
  coupling_.resize(S);
  border_block_.resize(S);
  solved_coupling_.resize(S);
  solved_border_.resize(S);
  y_.resize(S);
  factor_.reserve(S);
  for (int k = 0; k < S; ++k) {
    diag_[k].setZero(size_[k], size_[k]);
    if (k > 0) {
      coupling_[k].setZero(size_[k], size_[k - 1]);
      solved_coupling_[k].setZero(size_[k - 1], size_[k]);
    }
    border_block_[k].setZero(border_, size_[k]);
    solved_border_[k].setZero(size_[k], border_);
    y_[k].setZero(size_[k]);
    factor_.emplace_back(size_[k]);
  }
  border_diag_.setZero(border_, border_);
  border_factor_ = DenseLdlt(border_);
  y_border_.setZero(border_);
  // Every entry must couple a stage with itself, its neighbour or the
  // border.
  auto check = [&](Place a, Place b, const char* what, int e) {
    if (a.block == S || b.block == S || std::abs(a.block - b.block) <= 1) {
      return;
    }
    throw std::invalid_argument(std::string("BlockKkt: ") + what + " entry " +
                                std::to_string(e) + " couples stages " +
                                std::to_string(a.block) + " and " +
                                std::to_string(b.block));
  };
  for (int e = 0; e < dims.nnz_jac; ++e) {
    check(RowPlace(jac_rows[e]), VarPlace(jac_cols[e]), "Jacobian", e);
  }
  for (int e = 0; e < dims.nnz_hess; ++e) {
    check(VarPlace(hess_rows[e]), VarPlace(hess_cols[e]), "Hessian", e);
  }
  jac_rows_.assign(jac_rows, jac_rows + dims.nnz_jac);
  jac_cols_.assign(jac_cols, jac_cols + dims.nnz_jac);
  hess_rows_.assign(hess_rows, hess_rows + dims.nnz_hess);
  hess_cols_.assign(hess_cols, hess_cols + dims.nnz_hess);
  jac_.resize(dims.nnz_jac);
  hess_.resize(dims.nnz_hess);
  d_w_.resize(n_);
  d_c_.resize(m_);
  rhs_.resize(n_ + m_);
  x_.resize(n_ + m_);
  residual_.resize(n_ + m_);
}

void BlockKkt::Add(Place a, Place b, double v) {
  const int S = num_stages();
  if (a.block == S && b.block == S) {
    border_diag_(a.offset, b.offset) += v;
    if (a.offset != b.offset) border_diag_(b.offset, a.offset) += v;
  } else if (a.block == S) {
    border_block_[b.block](a.offset, b.offset) += v;
  } else if (b.block == S) {
    border_block_[a.block](b.offset, a.offset) += v;
  } else if (a.block == b.block) {
    diag_[a.block](a.offset, b.offset) += v;
    if (a.offset != b.offset) diag_[a.block](b.offset, a.offset) += v;
  } else if (a.block > b.block) {
    coupling_[a.block](a.offset, b.offset) += v;
  } else {
    coupling_[b.block](b.offset, a.offset) += v;
  }
}

void BlockKkt::Factorize(const double* jac_values, const double* hess_values,
                         const double* d_w, const double* d_c) {
  const int S = num_stages();
  for (int k = 0; k < S; ++k) {
    diag_[k].setZero();
    if (k > 0) coupling_[k].setZero();
    border_block_[k].setZero();
  }
  border_diag_.setZero();
  std::copy(jac_values, jac_values + jac_.size(), jac_.begin());
  std::copy(hess_values, hess_values + hess_.size(), hess_.begin());
  std::copy(d_w, d_w + n_, d_w_.begin());
  std::copy(d_c, d_c + m_, d_c_.begin());
  // ||K||_inf, the largest row sum (rows of the lower triangle and their
  // mirrors).
  std::fill(residual_.begin(), residual_.end(), 0.0);
  for (int j = 0; j < n_; ++j) residual_[j] += std::abs(d_w[j]);
  for (int r = 0; r < m_; ++r) residual_[n_ + r] += std::abs(d_c[r]);
  for (size_t e = 0; e < jac_.size(); ++e) {
    residual_[n_ + jac_rows_[e]] += std::abs(jac_[e]);
    residual_[jac_cols_[e]] += std::abs(jac_[e]);
  }
  for (size_t e = 0; e < hess_.size(); ++e) {
    residual_[hess_rows_[e]] += std::abs(hess_[e]);
    if (hess_rows_[e] != hess_cols_[e]) {
      residual_[hess_cols_[e]] += std::abs(hess_[e]);
    }
  }
  norm_ = *std::max_element(residual_.begin(), residual_.end());
  for (size_t e = 0; e < jac_rows_.size(); ++e) {
    Add(RowPlace(jac_rows_[e]), VarPlace(jac_cols_[e]), jac_values[e]);
  }
  for (size_t e = 0; e < hess_rows_.size(); ++e) {
    Add(VarPlace(hess_rows_[e]), VarPlace(hess_cols_[e]), hess_values[e]);
  }
  for (int j = 0; j < n_; ++j) Add(VarPlace(j), VarPlace(j), d_w[j]);
  for (int r = 0; r < m_; ++r) Add(RowPlace(r), RowPlace(r), -d_c[r]);

  // Block elimination, stage after stage; the border last.
  for (int k = 0; k < S; ++k) {
    factor_[k].Factorize(diag_[k]);
    if (border_ > 0) {
      solved_border_[k] = border_block_[k].transpose();
      factor_[k].Solve(solved_border_[k]);
      border_diag_.noalias() -= border_block_[k] * solved_border_[k];
    }
    if (k + 1 < S) {
      solved_coupling_[k + 1] = coupling_[k + 1].transpose();
      factor_[k].Solve(solved_coupling_[k + 1]);
      diag_[k + 1].noalias() -= coupling_[k + 1] * solved_coupling_[k + 1];
      if (border_ > 0) {
        border_block_[k + 1].noalias() -=
            border_block_[k] * solved_coupling_[k + 1];
      }
    }
  }
  if (border_ > 0) border_factor_.Factorize(border_diag_);
}

Inertia BlockKkt::inertia() const {
  Inertia sum;
  auto add = [&](const Inertia& i) {
    sum.positive += i.positive;
    sum.negative += i.negative;
    sum.zero += i.zero;
  };
  for (const DenseLdlt& f : factor_) add(f.inertia());
  if (border_ > 0) add(border_factor_.inertia());
  return sum;
}

double BlockKkt::Solve(double* r, int max_refinement) const {
  const int N = n_ + m_;
  std::copy(r, r + N, rhs_.begin());
  std::copy(r, r + N, x_.begin());
  SolveOnce(x_.data());
  double rnorm = 0;
  for (int i = 0; i < N; ++i) rnorm = std::max(rnorm, std::abs(rhs_[i]));
  double relative = 0;
  for (int step = 0;; ++step) {
    Multiply(x_.data(), residual_.data());
    double res = 0, xnorm = 0;
    for (int i = 0; i < N; ++i) {
      residual_[i] = rhs_[i] - residual_[i];
      res = std::max(res, std::abs(residual_[i]));
      xnorm = std::max(xnorm, std::abs(x_[i]));
    }
    const double scale = norm_ * xnorm + rnorm;
    relative = scale > 0 ? res / scale : res;
    if (relative <= 1e-15 || step >= max_refinement) break;
    SolveOnce(residual_.data());
    for (int i = 0; i < N; ++i) x_[i] += residual_[i];
  }
  std::copy(x_.begin(), x_.end(), r);
  return relative;
}

void BlockKkt::Multiply(const double* x, double* out) const {
  const double* y = x + n_;  // The row part.
  double* out_rows = out + n_;
  for (int j = 0; j < n_; ++j) out[j] = d_w_[j] * x[j];
  for (int r = 0; r < m_; ++r) out_rows[r] = -d_c_[r] * y[r];
  for (size_t e = 0; e < jac_.size(); ++e) {
    out_rows[jac_rows_[e]] += jac_[e] * x[jac_cols_[e]];
    out[jac_cols_[e]] += jac_[e] * y[jac_rows_[e]];
  }
  for (size_t e = 0; e < hess_.size(); ++e) {
    out[hess_rows_[e]] += hess_[e] * x[hess_cols_[e]];
    if (hess_rows_[e] != hess_cols_[e]) {
      out[hess_cols_[e]] += hess_[e] * x[hess_rows_[e]];
    }
  }
}

void BlockKkt::SolveOnce(double* r) const {
  const int S = num_stages();
  for (int j = 0; j < n_; ++j) {
    const Place p = VarPlace(j);
    (p.block == S ? y_border_[p.offset] : y_[p.block][p.offset]) = r[j];
  }
  for (int i = 0; i < m_; ++i) {
    const Place p = RowPlace(i);
    y_[p.block][p.offset] = r[n_ + i];
  }
  // y = L^{-1} r: L_{k,k-1} = C_k S_{k-1}^{-1}, L_{G,k} = B_k S_k^{-1}.
  for (int k = 0; k < S; ++k) {
    if (k > 0) y_[k].noalias() -= solved_coupling_[k].transpose() * y_[k - 1];
    if (border_ > 0)
      y_border_.noalias() -= solved_border_[k].transpose() * y_[k];
  }
  // x = L^{-T} D^{-1} y.
  if (border_ > 0) border_factor_.Solve(y_border_);
  for (int k = S - 1; k >= 0; --k) {
    factor_[k].Solve(y_[k]);
    if (k + 1 < S) y_[k].noalias() -= solved_coupling_[k + 1] * y_[k + 1];
    if (border_ > 0) y_[k].noalias() -= solved_border_[k] * y_border_;
  }
  for (int j = 0; j < n_; ++j) {
    const Place p = VarPlace(j);
    r[j] = p.block == S ? y_border_[p.offset] : y_[p.block][p.offset];
  }
  for (int i = 0; i < m_; ++i) {
    const Place p = RowPlace(i);
    r[n_ + i] = y_[p.block][p.offset];
  }
}

}  // namespace trajbench::solvers
