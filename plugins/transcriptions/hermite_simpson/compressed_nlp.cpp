// Compressed Hermite-Simpson: values, exact sparse Jacobian and exact sparse
// Hessian of the Lagrangian.
//
// Notation. Interval k joins knots a = k and b = k + 1; S = t_f - t_0 (a
// variable if the final time is free), dtau = tau_b - tau_a, h = dtau S,
// t_p = t_0 + tau_p S. A knot's point is z_p = (x_p, u_p); at a point the
// problem's derivatives are taken in (y, t) = (x, u, t). The local
// variables of the interval are q = (z_a, u_c, z_b[, S]) (nq of them; their
// global indices increase in this order, so a local lower triangle is a
// global one).
//
// First derivatives. With F_p = df/d(y, t) at knot p,
//   X = dx_c/dq:  I/2 + (h/8) F_a,x  (x_a),   (h/8) F_a,u  (u_a),
//                 I/2 - (h/8) F_b,x  (x_b),  -(h/8) F_b,u  (u_b),  0 (u_c),
//                 (dtau/8)(f_a - f_b) + (h/8)(tau_a F_a,t - tau_b F_b,t) (S),
// and a midpoint function phi(x_c, u_c, t_c) with gradient g has
//   dphi/dq = g_x X + g_u [u_c columns] + tau_c g_t [S column].
//
// Second derivatives. The Lagrangian of the interval is
//   lambda^T D + sigma S (4 dtau/6) L_c + nu_c^T c_c + beta^T x_c[bounded]
//   = lambda^T (x_b - x_a) - (dtau/6) S lambda^T (f_a + f_b)
//     + G(x_c(q), u_c, S),
//   G(x, u, S) = S phi(x, u, t_0 + tau_c S) + chi(x, u, t_0 + tau_c S)
//                + beta^T x,
//   phi = mubar^T f + wbar L,  mubar = -(4 dtau/6) lambda,
//   wbar = sigma (4 dtau/6),  chi = nu_c^T c.
// Second-order chain rule through r(q) = (x_c(q), u_c, S), with R = dr/dq
// (rows X, then the unit rows of u_c and S):
//   d2/dq2 G(r(q)) = R^T Hr R + sum_i gamma_i d2 x_c,i/dq2,
//   gamma = dG/dx_c = S phi_x + chi_x + beta,
// where Hr, the Hessian of G in (x, u, S) with x held independent, comes
// from the point Hessian H of S phi + chi in (y, t) at the midpoint (the
// same reduction as the collocation engine's, ../common/collocation_nlp.h):
//   Hr_yy = H_yy,  Hr_yS = phi_y + tau_c H_yt,
//   Hr_SS = 2 tau_c phi_t + tau_c^2 H_tt.
// The curvature of x_c itself: x_c is linear in x_a, x_b except for
// (dtau/8) S (f(t_a, y_a) - f(t_b, y_b)), so with gamma held fixed
//   sum_i gamma_i d2 x_c,i/dq2 = d2/dq2 [ S ((dtau/8) gamma)^T f_a
//                                        - S ((dtau/8) gamma)^T f_b ]:
// the Hessians of f at both knots, weighted by +-(dtau/8) gamma per unit S.
// These are knot terms of the same shape as the defect's own
// -(dtau/6) S lambda^T f_p and the Simpson weight of L_p, so every knot p
// gets one point Hessian with the per-unit-S weight
//   m_p = sum over its intervals of (-(dtau/6) lambda +- (dtau/8) gamma)
// (+ at the interval's start, - at its end), reduced to (z_p, S) by
//   yy: H_yy,  yS: psi_y + tau_p H_yt,  SS: 2 tau_p psi_t + tau_p^2 H_tt,
//   psi = m_p^T f + sigma quad_p L.
// So a Hessian costs one point Hessian per knot and per midpoint, as the
// separated form's, plus first derivatives at every point (for X and
// gamma) and the (w + 1) x nq products R^T Hr R.
#include "compressed_nlp.h"

#include <algorithm>
#include <map>
#include <utility>

namespace trajbench::hermite_simpson {

CompressedNlp::CompressedNlp(const Problem& problem, const Grid& grid,
                             const Trajectory& guess)
    : problem_(problem), info_(problem.info()), tau_(grid.tau) {
  N_ = grid.intervals();
  nx_ = info_.nx();
  nu_ = info_.nu();
  nc_ = info_.num_path;
  w_ = nx_ + nu_;
  nz_ = w_ + 1;
  stride_ = w_ + nu_;
  free_ = info_.free_final_time;
  nq_ = 2 * w_ + nu_ + (free_ ? 1 : 0);
  t_index_ = free_ ? N_ * stride_ + w_ : -1;
  t0_ = info_.initial_time;
  fixed_span_ = info_.final_time - info_.initial_time;
  for (int i = 0; i < nx_; ++i) {
    if (info_.x_lower[i] > -kInfinity || info_.x_upper[i] < kInfinity) {
      bounded_.push_back(i);
    }
  }
  nb_ = static_cast<int>(bounded_.size());

  dims_.n = N_ * stride_ + w_ + (free_ ? 1 : 0);
  row_knot_path_ = N_ * nx_;
  row_mid_path_ = row_knot_path_ + (N_ + 1) * nc_;
  row_mid_bound_ = row_mid_path_ + N_ * nc_;
  dims_.m = row_mid_bound_ + N_ * nb_;

  const int nk = w_ + (free_ ? 1 : 0);  // A knot's columns.
  const int nbq = 2 * w_ + (free_ ? 1 : 0);
  jac_knot_path_ = N_ * nx_ * nq_;
  jac_mid_path_ = jac_knot_path_ + (N_ + 1) * nc_ * nk;
  jac_mid_bound_ = jac_mid_path_ + N_ * nc_ * nq_;
  dims_.nnz_jac = jac_mid_bound_ + N_ * nb_ * nbq;

  // Hessian: the union of the intervals' local lower triangles (a knot's
  // entries are among those of its intervals).
  std::map<std::pair<int, int>, int> entries;
  for (int k = 0; k < N_; ++k) {
    for (int i = 0; i < nq_; ++i) {
      for (int j = 0; j <= i; ++j) {
        entries[{LocalColumn(k, i), LocalColumn(k, j)}] = 0;
      }
    }
  }
  int e = 0;
  for (auto& [rc, pos] : entries) {
    pos = e++;
    hess_rows_.push_back(rc.first);
    hess_cols_.push_back(rc.second);
  }
  dims_.nnz_hess = e;
  for (int k = 0; k < N_; ++k) {
    for (int i = 0; i < nq_; ++i) {
      for (int j = 0; j <= i; ++j) {
        interval_pos_.push_back(
            entries.at({LocalColumn(k, i), LocalColumn(k, j)}));
      }
    }
  }
  auto knot_column = [&](int p, int j) {
    return j < w_ ? p * stride_ + j : t_index_;
  };
  for (int p = 0; p <= N_; ++p) {
    for (int i = 0; i < nk; ++i) {
      for (int j = 0; j <= i; ++j) {
        knot_pos_.push_back(entries.at({knot_column(p, i), knot_column(p, j)}));
      }
    }
  }

  // Workspace.
  fk_.resize((N_ + 1) * nx_);
  Fk_.resize((N_ + 1) * nx_ * nz_);
  gk_.resize(nz_);
  xc_.resize(N_ * nx_);
  X_.resize(N_ * nx_ * nq_);
  fc_.resize(nx_);
  Fc_.resize(nx_ * nz_);
  gc_.resize(nz_);
  cc_.resize(std::max(1, nc_));
  Cc_.resize(std::max(1, nc_ * nz_));
  H_.resize(nz_ * nz_);
  Hr_.resize((w_ + 1) * (w_ + 1));
  T_.resize((w_ + 1) * nq_);
  local_.resize(nq_ * nq_);
  mk_.resize((N_ + 1) * nx_);
  gamma_.resize(nx_);
  mu_.resize(nx_);
  phig_.resize(nz_);
  th_.resize((nx_ + 1) * (nx_ + 1));
  tg_.resize(nx_ + 1);
  row_.resize(nq_);

  // Initial point: the guess's interpolant at the knots and midpoints.
  z0_.assign(dims_.n, 0.0);
  const double g0 = guess.initial_time(), gspan = guess.final_time() - g0;
  for (int p = 0; p <= N_; ++p) {
    const double t = g0 + tau_[p] * gspan;
    guess.State(t, &z0_[p * stride_]);
    guess.Control(t, &z0_[p * stride_ + nx_]);
    if (p < N_) {
      guess.Control(g0 + 0.5 * (tau_[p] + tau_[p + 1]) * gspan,
                    &z0_[p * stride_ + w_]);
    }
  }
  if (free_) z0_[t_index_] = guess.final_time();
}

double CompressedNlp::Span(const double* z) const {
  return free_ ? z[t_index_] - t0_ : fixed_span_;
}

int CompressedNlp::LocalColumn(int k, int j) const {
  // z_a, u_c and z_b are contiguous in z: (x_k, u_k, u_ck, x_{k+1}, u_{k+1}).
  return j < 2 * w_ + nu_ ? k * stride_ + j : t_index_;
}

double CompressedNlp::KnotQuad(int p) const {
  double q = 0;
  if (p > 0) q += (tau_[p] - tau_[p - 1]) / 6;
  if (p < N_) q += (tau_[p + 1] - tau_[p]) / 6;
  return q;
}

EvalStatus CompressedNlp::Fail(EvalStatus s) {
  error_ = problem_.last_error();
  return s;
}

EvalStatus CompressedNlp::KnotDynamics(const double* z, bool jacobian) {
  const double span = Span(z);
  for (int p = 0; p <= N_; ++p) {
    const double* y = z + p * stride_;
    EvalStatus st =
        problem_.Dynamics(t0_ + tau_[p] * span, y, y + nx_, &fk_[p * nx_],
                          jacobian ? &Fk_[p * nx_ * nz_] : nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
  }
  return EvalStatus::kOk;
}

void CompressedNlp::MidpointStates(const double* z, bool jacobian) {
  const double span = Span(z);
  const int cb = w_ + nu_, cs = 2 * w_ + nu_;
  for (int k = 0; k < N_; ++k) {
    const double dtau = tau_[k + 1] - tau_[k], h = dtau * span;
    const double* xa = z + k * stride_;
    const double* xb = z + (k + 1) * stride_;
    const double* fa = &fk_[k * nx_];
    const double* fb = &fk_[(k + 1) * nx_];
    double* xc = &xc_[k * nx_];
    for (int i = 0; i < nx_; ++i) {
      xc[i] = 0.5 * (xa[i] + xb[i]) + h / 8 * (fa[i] - fb[i]);
    }
    if (!jacobian) continue;
    const double* Fa = &Fk_[k * nx_ * nz_];
    const double* Fb = &Fk_[(k + 1) * nx_ * nz_];
    double* X = &X_[k * nx_ * nq_];
    std::fill(X, X + nx_ * nq_, 0.0);
    for (int i = 0; i < nx_; ++i) {
      double* row = X + i * nq_;
      for (int j = 0; j < w_; ++j) {
        row[j] = h / 8 * Fa[i * nz_ + j];
        row[cb + j] = -h / 8 * Fb[i * nz_ + j];
      }
      row[i] += 0.5;
      row[cb + i] += 0.5;
      if (free_) {
        row[cs] =
            dtau / 8 * (fa[i] - fb[i]) +
            h / 8 *
                (tau_[k] * Fa[i * nz_ + w_] - tau_[k + 1] * Fb[i * nz_ + w_]);
      }
    }
  }
}

void CompressedNlp::Bounds(double* zl, double* zu, double* gl,
                           double* gu) const noexcept {
  for (int p = 0; p <= N_; ++p) {
    for (int i = 0; i < nx_; ++i) {
      PointStateBounds(info_, i, p == 0, p == N_, &zl[p * stride_ + i],
                       &zu[p * stride_ + i]);
    }
    for (int j = 0; j < nu_; ++j) {
      zl[p * stride_ + nx_ + j] = info_.u_lower[j];
      zu[p * stride_ + nx_ + j] = info_.u_upper[j];
      if (p < N_) {
        zl[p * stride_ + w_ + j] = info_.u_lower[j];
        zu[p * stride_ + w_ + j] = info_.u_upper[j];
      }
    }
  }
  if (free_) {
    zl[t_index_] = info_.final_time_min;
    zu[t_index_] = info_.final_time_max;
  }
  std::fill(gl, gl + row_knot_path_, 0.0);
  std::fill(gu, gu + row_knot_path_, 0.0);
  std::fill(gl + row_knot_path_, gl + row_mid_bound_, -kInfinity);
  std::fill(gu + row_knot_path_, gu + row_mid_bound_, 0.0);
  for (int k = 0; k < N_; ++k) {
    for (int b = 0; b < nb_; ++b) {
      gl[row_mid_bound_ + k * nb_ + b] = info_.x_lower[bounded_[b]];
      gu[row_mid_bound_ + k * nb_ + b] = info_.x_upper[bounded_[b]];
    }
  }
}

void CompressedNlp::InitialPoint(double* z) const noexcept {
  std::copy(z0_.begin(), z0_.end(), z);
}

void CompressedNlp::JacobianStructure(int* rows, int* cols) const noexcept {
  int e = 0;
  for (int k = 0; k < N_; ++k) {
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nq_; ++j, ++e) {
        rows[e] = k * nx_ + i;
        cols[e] = LocalColumn(k, j);
      }
    }
  }
  for (int p = 0; p <= N_; ++p) {
    for (int r = 0; r < nc_; ++r) {
      for (int j = 0; j < w_ + (free_ ? 1 : 0); ++j, ++e) {
        rows[e] = row_knot_path_ + p * nc_ + r;
        cols[e] = j < w_ ? p * stride_ + j : t_index_;
      }
    }
  }
  for (int k = 0; k < N_; ++k) {
    for (int r = 0; r < nc_; ++r) {
      for (int j = 0; j < nq_; ++j, ++e) {
        rows[e] = row_mid_path_ + k * nc_ + r;
        cols[e] = LocalColumn(k, j);
      }
    }
  }
  // x_c does not depend on u_c.
  for (int k = 0; k < N_; ++k) {
    for (int b = 0; b < nb_; ++b) {
      for (int j = 0; j < nq_; ++j) {
        if (j >= w_ && j < w_ + nu_) continue;
        rows[e] = row_mid_bound_ + k * nb_ + b;
        cols[e++] = LocalColumn(k, j);
      }
    }
  }
}

void CompressedNlp::HessianStructure(int* rows, int* cols) const noexcept {
  std::copy(hess_rows_.begin(), hess_rows_.end(), rows);
  std::copy(hess_cols_.begin(), hess_cols_.end(), cols);
}

EvalStatus CompressedNlp::EvalF(const double* z, double* f) noexcept {
  EvalStatus st = KnotDynamics(z, false);
  if (st != EvalStatus::kOk) return st;
  MidpointStates(z, false);
  const double span = Span(z);
  double sum = 0, l;
  for (int p = 0; p <= N_; ++p) {
    const double* y = z + p * stride_;
    st = problem_.RunningCost(t0_ + tau_[p] * span, y, y + nx_, &l, nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
    sum += KnotQuad(p) * l;
  }
  for (int k = 0; k < N_; ++k) {
    const double tc = t0_ + 0.5 * (tau_[k] + tau_[k + 1]) * span;
    st = problem_.RunningCost(tc, &xc_[k * nx_], z + k * stride_ + w_, &l,
                              nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
    sum += 4 * (tau_[k + 1] - tau_[k]) / 6 * l;
  }
  double phi;
  st = problem_.TerminalCost(t0_ + span, z + N_ * stride_, &phi, nullptr);
  if (st != EvalStatus::kOk) return Fail(st);
  *f = span * sum + phi;
  return EvalStatus::kOk;
}

EvalStatus CompressedNlp::EvalGradF(const double* z, double* g) noexcept {
  EvalStatus st = KnotDynamics(z, true);
  if (st != EvalStatus::kOk) return st;
  MidpointStates(z, true);
  const double span = Span(z);
  std::fill(g, g + dims_.n, 0.0);
  double l;
  for (int p = 0; p <= N_; ++p) {
    const double* y = z + p * stride_;
    st = problem_.RunningCost(t0_ + tau_[p] * span, y, y + nx_, &l, gk_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    const double q = KnotQuad(p);
    for (int j = 0; j < w_; ++j) g[p * stride_ + j] += span * q * gk_[j];
    if (free_) g[t_index_] += q * (l + span * tau_[p] * gk_[w_]);
  }
  const int cu = w_, cs = 2 * w_ + nu_;
  for (int k = 0; k < N_; ++k) {
    const double dtau = tau_[k + 1] - tau_[k];
    const double tauc = 0.5 * (tau_[k] + tau_[k + 1]);
    st = problem_.RunningCost(t0_ + tauc * span, &xc_[k * nx_],
                              z + k * stride_ + w_, &l, gc_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    // d(S (4 dtau/6) L_c)/dq = S (4 dtau/6) (g_x X + g_u + tau_c g_t)
    // + (4 dtau/6) L_c in the S column.
    const double coef = span * 4 * dtau / 6;
    const double* X = &X_[k * nx_ * nq_];
    std::fill(row_.begin(), row_.end(), 0.0);
    for (int i = 0; i < nx_; ++i) {
      for (int j = 0; j < nq_; ++j) row_[j] += gc_[i] * X[i * nq_ + j];
    }
    for (int m = 0; m < nu_; ++m) row_[cu + m] += gc_[nx_ + m];
    if (free_) row_[cs] += tauc * gc_[w_];
    for (int j = 0; j < nq_; ++j) g[LocalColumn(k, j)] += coef * row_[j];
    if (free_) g[t_index_] += 4 * dtau / 6 * l;
  }
  double phi;
  st = problem_.TerminalCost(t0_ + span, z + N_ * stride_, &phi, tg_.data());
  if (st != EvalStatus::kOk) return Fail(st);
  for (int i = 0; i < nx_; ++i) g[N_ * stride_ + i] += tg_[i];
  if (free_) g[t_index_] += tg_[nx_];
  return EvalStatus::kOk;
}

EvalStatus CompressedNlp::EvalG(const double* z, double* g) noexcept {
  EvalStatus st = KnotDynamics(z, false);
  if (st != EvalStatus::kOk) return st;
  MidpointStates(z, false);
  const double span = Span(z);
  for (int k = 0; k < N_; ++k) {
    const double h = (tau_[k + 1] - tau_[k]) * span;
    const double tc = t0_ + 0.5 * (tau_[k] + tau_[k + 1]) * span;
    const double* xc = &xc_[k * nx_];
    const double* uc = z + k * stride_ + w_;
    st = problem_.Dynamics(tc, xc, uc, fc_.data(), nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
    const double* xa = z + k * stride_;
    const double* xb = z + (k + 1) * stride_;
    const double* fa = &fk_[k * nx_];
    const double* fb = &fk_[(k + 1) * nx_];
    for (int i = 0; i < nx_; ++i) {
      g[k * nx_ + i] = xb[i] - xa[i] - h / 6 * (fa[i] + 4 * fc_[i] + fb[i]);
    }
    if (nc_ > 0) {
      st = problem_.PathConstraints(tc, xc, uc, g + row_mid_path_ + k * nc_,
                                    nullptr);
      if (st != EvalStatus::kOk) return Fail(st);
    }
    for (int b = 0; b < nb_; ++b) {
      g[row_mid_bound_ + k * nb_ + b] = xc[bounded_[b]];
    }
  }
  for (int p = 0; p <= N_ && nc_ > 0; ++p) {
    const double* y = z + p * stride_;
    st = problem_.PathConstraints(t0_ + tau_[p] * span, y, y + nx_,
                                  g + row_knot_path_ + p * nc_, nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
  }
  return EvalStatus::kOk;
}

EvalStatus CompressedNlp::EvalJacobian(const double* z, double* v) noexcept {
  EvalStatus st = KnotDynamics(z, true);
  if (st != EvalStatus::kOk) return st;
  MidpointStates(z, true);
  const double span = Span(z);
  const int cu = w_, cb = w_ + nu_, cs = 2 * w_ + nu_;
  // dphi/dq of a midpoint function with gradient grad (nz) into out (nq).
  auto through_midpoint = [&](const double* X, const double* grad, double tauc,
                              double* out) {
    std::fill(out, out + nq_, 0.0);
    for (int l = 0; l < nx_; ++l) {
      for (int j = 0; j < nq_; ++j) out[j] += grad[l] * X[l * nq_ + j];
    }
    for (int m = 0; m < nu_; ++m) out[cu + m] += grad[nx_ + m];
    if (free_) out[cs] += tauc * grad[w_];
  };
  for (int k = 0; k < N_; ++k) {
    const double dtau = tau_[k + 1] - tau_[k], h = dtau * span;
    const double tauc = 0.5 * (tau_[k] + tau_[k + 1]);
    const double* xc = &xc_[k * nx_];
    const double* uc = z + k * stride_ + w_;
    st = problem_.Dynamics(t0_ + tauc * span, xc, uc, fc_.data(), Fc_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    const double* X = &X_[k * nx_ * nq_];
    const double* fa = &fk_[k * nx_];
    const double* fb = &fk_[(k + 1) * nx_];
    const double* Fa = &Fk_[k * nx_ * nz_];
    const double* Fb = &Fk_[(k + 1) * nx_ * nz_];
    for (int i = 0; i < nx_; ++i) {
      double* D = v + (k * nx_ + i) * nq_;
      // -(4h/6) df_c,i/dq.
      through_midpoint(X, &Fc_[i * nz_], tauc, D);
      for (int j = 0; j < nq_; ++j) D[j] *= -4 * h / 6;
      for (int j = 0; j < w_; ++j) {
        D[j] -= h / 6 * Fa[i * nz_ + j];
        D[cb + j] -= h / 6 * Fb[i * nz_ + j];
      }
      D[i] -= 1.0;
      D[cb + i] += 1.0;
      if (free_) {
        D[cs] -=
            dtau / 6 * (fa[i] + 4 * fc_[i] + fb[i]) +
            h / 6 *
                (tau_[k] * Fa[i * nz_ + w_] + tau_[k + 1] * Fb[i * nz_ + w_]);
      }
    }
    if (nc_ > 0) {
      st = problem_.PathConstraints(t0_ + tauc * span, xc, uc, cc_.data(),
                                    Cc_.data());
      if (st != EvalStatus::kOk) return Fail(st);
      for (int r = 0; r < nc_; ++r) {
        through_midpoint(X, &Cc_[r * nz_], tauc,
                         v + jac_mid_path_ + (k * nc_ + r) * nq_);
      }
    }
    const int nbq = 2 * w_ + (free_ ? 1 : 0);
    for (int b = 0; b < nb_; ++b) {
      double* out = v + jac_mid_bound_ + (k * nb_ + b) * nbq;
      const double* row = X + bounded_[b] * nq_;
      int e = 0;
      for (int j = 0; j < nq_; ++j) {
        if (j >= cu && j < cb) continue;
        out[e++] = row[j];
      }
    }
  }
  const int nk = w_ + (free_ ? 1 : 0);
  for (int p = 0; p <= N_ && nc_ > 0; ++p) {
    const double* y = z + p * stride_;
    st = problem_.PathConstraints(t0_ + tau_[p] * span, y, y + nx_, cc_.data(),
                                  Cc_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    for (int r = 0; r < nc_; ++r) {
      double* out = v + jac_knot_path_ + (p * nc_ + r) * nk;
      for (int j = 0; j < w_; ++j) out[j] = Cc_[r * nz_ + j];
      if (free_) out[w_] = tau_[p] * Cc_[r * nz_ + w_];
    }
  }
  return EvalStatus::kOk;
}

EvalStatus CompressedNlp::EvalHessian(const double* z, double sigma,
                                      const double* lambda,
                                      double* v) noexcept {
  EvalStatus st = KnotDynamics(z, true);
  if (st != EvalStatus::kOk) return st;
  MidpointStates(z, true);
  const double span = Span(z);
  const int cu = w_, cs = 2 * w_ + nu_, W = w_ + 1;
  const int tri = nq_ * (nq_ + 1) / 2;
  std::fill(v, v + dims_.nnz_hess, 0.0);
  std::fill(mk_.begin(), mk_.end(), 0.0);
  auto H = [&](int r, int c) { return H_[c * nz_ + r]; };

  // Midpoints: R^T Hr R, and gamma into the knot weights.
  for (int k = 0; k < N_; ++k) {
    const double dtau = tau_[k + 1] - tau_[k];
    const double tauc = 0.5 * (tau_[k] + tau_[k + 1]);
    const double tc = t0_ + tauc * span;
    const double* xc = &xc_[k * nx_];
    const double* uc = z + k * stride_ + w_;
    const double* lam = lambda + k * nx_;
    const double wbar = sigma * 4 * dtau / 6;
    st = problem_.Dynamics(tc, xc, uc, fc_.data(), Fc_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    double l;
    st = problem_.RunningCost(tc, xc, uc, &l, gc_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    // phi's gradient per unit S: mubar^T F_c + wbar dL_c.
    for (int j = 0; j < nz_; ++j) {
      double s = wbar * gc_[j];
      for (int i = 0; i < nx_; ++i) {
        s += -4 * dtau / 6 * lam[i] * Fc_[i * nz_ + j];
      }
      phig_[j] = s;
    }
    for (int i = 0; i < nx_; ++i) gamma_[i] = span * phig_[i];
    const double* nu = nullptr;
    if (nc_ > 0) {
      nu = lambda + row_mid_path_ + k * nc_;
      st = problem_.PathConstraints(tc, xc, uc, cc_.data(), Cc_.data());
      if (st != EvalStatus::kOk) return Fail(st);
      for (int r = 0; r < nc_; ++r) {
        for (int i = 0; i < nx_; ++i) gamma_[i] += nu[r] * Cc_[r * nz_ + i];
      }
    }
    for (int b = 0; b < nb_; ++b) {
      gamma_[bounded_[b]] += lambda[row_mid_bound_ + k * nb_ + b];
    }
    for (int i = 0; i < nx_; ++i) mu_[i] = span * -4 * dtau / 6 * lam[i];
    st = problem_.PointHessian(tc, xc, uc, mu_.data(), span * wbar, nu,
                               H_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    // Hr in (x_c, u_c[, S]).
    for (int a = 0; a < w_; ++a) {
      for (int b = 0; b < w_; ++b) Hr_[a * W + b] = H(a, b);
    }
    if (free_) {
      for (int a = 0; a < w_; ++a) {
        Hr_[a * W + w_] = Hr_[w_ * W + a] = phig_[a] + tauc * H(a, w_);
      }
      Hr_[w_ * W + w_] = 2 * tauc * phig_[w_] + tauc * tauc * H(w_, w_);
    }
    const int nr = free_ ? W : w_;  // Rows of R.
    const double* X = &X_[k * nx_ * nq_];
    // T = Hr R.
    for (int a = 0; a < nr; ++a) {
      double* t = &T_[a * nq_];
      for (int j = 0; j < nq_; ++j) {
        double s = 0;
        for (int b = 0; b < nx_; ++b) s += Hr_[a * W + b] * X[b * nq_ + j];
        t[j] = s;
      }
      for (int m = 0; m < nu_; ++m) t[cu + m] += Hr_[a * W + nx_ + m];
      if (free_) t[cs] += Hr_[a * W + w_];
    }
    // R^T T, lower triangle, scattered.
    const int* pos = &interval_pos_[k * tri];
    int e = 0;
    for (int i = 0; i < nq_; ++i) {
      for (int j = 0; j <= i; ++j, ++e) {
        double s = 0;
        for (int a = 0; a < nx_; ++a) s += X[a * nq_ + i] * T_[a * nq_ + j];
        if (i >= cu && i < cu + nu_) s += T_[(nx_ + i - cu) * nq_ + j];
        if (free_ && i == cs) s += T_[w_ * nq_ + j];
        v[pos[e]] += s;
      }
    }
    double* ma = &mk_[k * nx_];
    double* mb = &mk_[(k + 1) * nx_];
    for (int i = 0; i < nx_; ++i) {
      ma[i] += -dtau / 6 * lam[i] + dtau / 8 * gamma_[i];
      mb[i] += -dtau / 6 * lam[i] - dtau / 8 * gamma_[i];
    }
  }

  // Knots: one point Hessian each, with the weights m_p, the Simpson weight
  // of L_p and the knot's path multipliers; the terminal cost at the last.
  const int nk = w_ + (free_ ? 1 : 0);
  const int ktri = nk * (nk + 1) / 2;
  for (int p = 0; p <= N_; ++p) {
    const double* y = z + p * stride_;
    const double tp = t0_ + tau_[p] * span;
    const double wl = sigma * KnotQuad(p);
    const double* m = &mk_[p * nx_];
    for (int i = 0; i < nx_; ++i) mu_[i] = span * m[i];
    const double* nu = nc_ > 0 ? lambda + row_knot_path_ + p * nc_ : nullptr;
    st = problem_.PointHessian(tp, y, y + nx_, mu_.data(), span * wl, nu,
                               H_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    std::fill(local_.begin(), local_.begin() + nk * nk, 0.0);
    for (int a = 0; a < w_; ++a) {
      for (int b = 0; b <= a; ++b) local_[a * nk + b] = H(a, b);
    }
    if (free_) {
      double l;
      st = problem_.RunningCost(tp, y, y + nx_, &l, gk_.data());
      if (st != EvalStatus::kOk) return Fail(st);
      const double* F = &Fk_[p * nx_ * nz_];
      // psi = m^T f + wl L per unit S, and its gradient in (y, t).
      for (int j = 0; j < nz_; ++j) {
        double s = wl * gk_[j];
        for (int i = 0; i < nx_; ++i) s += m[i] * F[i * nz_ + j];
        phig_[j] = s;
      }
      for (int a = 0; a < w_; ++a) {
        local_[w_ * nk + a] = phig_[a] + tau_[p] * H(a, w_);
      }
      local_[w_ * nk + w_] =
          2 * tau_[p] * phig_[w_] + tau_[p] * tau_[p] * H(w_, w_);
    }
    if (p == N_) {
      // sigma Phi(t_0 + S, x_N): d/dS = d/dt_f.
      st = problem_.TerminalHessian(t0_ + span, y, sigma, th_.data());
      if (st != EvalStatus::kOk) return Fail(st);
      auto TH = [&](int r, int c) { return th_[c * (nx_ + 1) + r]; };
      for (int a = 0; a < nx_; ++a) {
        for (int b = 0; b <= a; ++b) local_[a * nk + b] += TH(a, b);
      }
      if (free_) {
        for (int a = 0; a < nx_; ++a) local_[w_ * nk + a] += TH(nx_, a);
        local_[w_ * nk + w_] += TH(nx_, nx_);
      }
    }
    const int* pos = &knot_pos_[p * ktri];
    int e = 0;
    for (int i = 0; i < nk; ++i) {
      for (int j = 0; j <= i; ++j) v[pos[e++]] += local_[i * nk + j];
    }
  }
  return EvalStatus::kOk;
}

EvalStatus CompressedNlp::ToTrajectory(const double* z,
                                       Trajectory* out) const noexcept {
  try {
    const double span = Span(z);
    Trajectory& tr = *out;
    tr = Trajectory{};
    tr.nx = nx_;
    tr.nu = nu_;
    tr.t.resize(N_ + 1);
    tr.x.resize((N_ + 1) * nx_);
    tr.u.resize((N_ + 1) * nu_);
    tr.xdot.resize((N_ + 1) * nx_);
    tr.u_mid.resize(N_ * nu_);
    for (int p = 0; p <= N_; ++p) {
      const double* y = z + p * stride_;
      tr.t[p] = t0_ + tau_[p] * span;
      std::copy(y, y + nx_, &tr.x[p * nx_]);
      std::copy(y + nx_, y + w_, &tr.u[p * nu_]);
      EvalStatus s =
          problem_.Dynamics(tr.t[p], y, y + nx_, &tr.xdot[p * nx_], nullptr);
      if (s != EvalStatus::kOk) {
        error_ = problem_.last_error();
        return s;
      }
      if (p < N_) {
        std::copy(y + w_, y + w_ + nu_, &tr.u_mid[p * nu_]);
        tr.constraint_times.push_back(t0_ +
                                      0.5 * (tau_[p] + tau_[p + 1]) * span);
      }
    }
    // The cubic's midpoint is x_c: the interpolant is the NLP's own.
    tr.state_interpolation = StateInterpolation::kCubicHermite;
    tr.control_interpolation = ControlInterpolation::kQuadraticMidpoint;
    return EvalStatus::kOk;
  } catch (const std::exception& e) {
    error_ = e.what();
    return EvalStatus::kFatal;
  }
}

}  // namespace trajbench::hermite_simpson
