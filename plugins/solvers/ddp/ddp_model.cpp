#include "ddp_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace trajbench::solvers {

DdpModel::DdpModel(const StageView& view, const NlpDims& dims,
                   const int* jac_rows, const int* jac_cols, int hess_nnz,
                   const int* hess_rows, const int* hess_cols)
    : n_(dims.n),
      m_(dims.m),
      nx_(view.num_states),
      dynamics_row_(view.dynamics_row) {
  const int S = view.num_stages();
  if (nx_ <= 0 || S < 2 || static_cast<int>(dynamics_row_.size()) != S - 1) {
    throw std::invalid_argument("the stage view declares no explicit dynamics");
  }
  const int g0 = view.var_begin[S], np = n_ - g0;
  std::vector<int> stage(n_, -1);  // -1: global.
  for (int k = 0; k < S; ++k) {
    for (int j = view.var_begin[k]; j < view.var_begin[k + 1]; ++j) {
      stage[j] = k;
    }
  }
  auto width = [&](int k) { return view.var_begin[k + 1] - view.var_begin[k]; };
  auto ypos = [&](int k, int j) {
    return stage[j] == k ? j - view.var_begin[k] : width(k) + (j - g0);
  };
  auto is_state = [&](int j) {
    return stage[j] >= 1 && j - view.var_begin[stage[j]] < nx_;
  };
  y_.resize(S);
  v_.resize(S - 1);
  for (int k = 0; k < S; ++k) {
    for (int j = view.var_begin[k]; j < view.var_begin[k + 1]; ++j) {
      y_[k].push_back(j);
    }
    for (int j = g0; j < n_; ++j) y_[k].push_back(j);
    if (k + 1 < S) {
      for (int j = view.var_begin[k + 1] + nx_; j < view.var_begin[k + 2];
           ++j) {
        v_[k].push_back(j);
      }
    }
  }
  grad_stage_.resize(n_);
  grad_pos_.resize(n_);
  for (int j = 0; j < n_; ++j) {
    grad_stage_[j] = stage[j] < 0 ? 0 : stage[j];
    grad_pos_[j] = ypos(grad_stage_[j], j);
  }
  auto name = [](int r, int c) {
    return "(" + std::to_string(r) + ", " + std::to_string(c) + ")";
  };
  hess_rows_.assign(hess_rows, hess_rows + hess_nnz);
  hess_cols_.assign(hess_cols, hess_cols + hess_nnz);
  hess_values_.assign(hess_nnz, 0.0);
  hess_slot_.resize(hess_nnz);
  for (int e = 0; e < hess_nnz; ++e) {
    const int r = hess_rows[e], c = hess_cols[e];
    const int a = stage[r], b = stage[c];
    if (a < 0 || b < 0 || a == b) {
      const int k = std::max({a, b, 0});
      hess_slot_[e] = {k, 0, ypos(k, r), ypos(k, c)};
      continue;
    }
    const int lo = std::min(a, b), hi = std::max(a, b);
    const int jl = a < b ? r : c, jh = a < b ? c : r;
    if (hi != lo + 1) {
      throw std::invalid_argument("the Hessian entry " + name(r, c) +
                                  " couples stages " + std::to_string(lo) +
                                  " and " + std::to_string(hi));
    }
    if (is_state(jh)) {
      throw std::invalid_argument(
          "the Hessian entry " + name(r, c) + " couples stage " +
          std::to_string(lo) + "'s variable " + std::to_string(jl) +
          " with the state of stage " + std::to_string(hi) +
          ", which a DDP stage cost cannot represent");
    }
    hess_slot_[e] = {lo, 1, jh - (view.var_begin[hi] + nx_), ypos(lo, jl)};
  }
  std::vector<int> row_step(m_, -1);
  for (int k = 0; k + 1 < S; ++k) {
    for (int i = 0; i < nx_; ++i) row_step[dynamics_row_[k] + i] = k;
  }
  jac_slot_.resize(dims.nnz_jac);
  for (int e = 0; e < dims.nnz_jac; ++e) {
    const int r = jac_rows[e], c = jac_cols[e], k = row_step[r];
    if (k < 0) {
      jac_slot_[e] = {-1, -1, 0, 0};
      continue;
    }
    const int i = r - dynamics_row_[k];
    if (stage[c] == k + 1) {
      const int local = c - view.var_begin[k + 1];
      if (local < nx_ && local != i) {
        throw std::invalid_argument("the dynamics row " + std::to_string(r) +
                                    " touches another state of stage " +
                                    std::to_string(k + 1));
      }
      jac_slot_[e] =
          local < nx_ ? JacSlot{k, -1, i, 0} : JacSlot{k, 1, i, local - nx_};
    } else if (stage[c] == k || stage[c] < 0) {
      jac_slot_[e] = {k, 0, i, ypos(k, c)};
    } else {
      throw std::invalid_argument("the dynamics row " + std::to_string(r) +
                                  " of stage " + std::to_string(k) +
                                  " touches variable " + std::to_string(c) +
                                  " of stage " + std::to_string(stage[c]));
    }
  }
  // Blocks. y_{k+1} = (x_{k+1}, r_{k+1}, p): A_k copies p, B_k copies v_k
  // into r_{k+1}; the rows of x_{k+1} are loaded.
  l_y_.resize(S);
  l_yy_.resize(S);
  v_x_.resize(S);
  v_xx_.resize(S);
  for (int k = 0; k < S; ++k) {
    const int ny = static_cast<int>(y_[k].size());
    l_y_[k].setZero(ny);
    l_yy_[k].setZero(ny, ny);
    v_x_[k].setZero(ny);
    v_xx_[k].setZero(ny, ny);
  }
  for (auto* vec : {&gap_, &k_, &q_v_, &q_y_, &lo_v_, &hi_v_}) {
    vec->resize(S - 1);
  }
  for (auto* mat :
       {&l_vy_, &a_, &b_, &big_k_, &q_vv_, &q_vy_, &q_yy_, &va_, &vb_}) {
    mat->resize(S - 1);
  }
  for (int k = 0; k + 1 < S; ++k) {
    const int ny = static_cast<int>(y_[k].size());
    const int ny1 = static_cast<int>(y_[k + 1].size());
    const int nv = static_cast<int>(v_[k].size());
    gap_[k].setZero(nx_);
    k_[k].setZero(nv);
    q_v_[k].setZero(nv);
    q_y_[k].setZero(ny);
    lo_v_[k].setZero(nv);
    hi_v_[k].setZero(nv);
    l_vy_[k].setZero(nv, ny);
    a_[k].setZero(ny1, ny);
    b_[k].setZero(ny1, nv);
    for (int g = 0; g < np; ++g) a_[k](ny1 - np + g, ny - np + g) = 1.0;
    for (int j = 0; j < nv; ++j) b_[k](nx_ + j, j) = 1.0;
    big_k_[k].setZero(nv, ny);
    q_vv_[k].setZero(nv, nv);
    q_vy_[k].setZero(nv, ny);
    q_yy_[k].setZero(ny, ny);
    va_[k].setZero(ny1, ny);
    vb_[k].setZero(ny1, nv);
  }
  dy0_.setZero(static_cast<int>(y_[0].size()));
  grad_.setZero(n_);
}

void DdpModel::Load(const double* grad, const double* hess_values,
                    const double* jac_values, const double* g) {
  const int S = num_stages();
  grad_ = Eigen::Map<const Eigen::VectorXd>(grad, n_);
  for (int k = 0; k < S; ++k) {
    l_y_[k].setZero();
    l_yy_[k].setZero();
  }
  for (int k = 0; k + 1 < S; ++k) {
    l_vy_[k].setZero();
    a_[k].topRows(nx_).setZero();
    b_[k].topRows(nx_).setZero();
    for (int i = 0; i < nx_; ++i) gap_[k][i] = -g[dynamics_row_[k] + i];
  }
  for (int j = 0; j < n_; ++j) l_y_[grad_stage_[j]][grad_pos_[j]] += grad[j];
  if (hess_values != nullptr) {
    for (size_t e = 0; e < hess_slot_.size(); ++e) {
      const HessSlot& s = hess_slot_[e];
      const double v = hess_values[e];
      hess_values_[e] = v;
      if (s.block == 1) {
        l_vy_[s.stage](s.a, s.b) += v;
      } else {
        l_yy_[s.stage](s.a, s.b) += v;
        if (s.a != s.b) l_yy_[s.stage](s.b, s.a) += v;
      }
    }
  }
  // The rows are x_{k+1} - F_k: F_k's derivatives are the negated entries.
  for (size_t e = 0; e < jac_slot_.size(); ++e) {
    const JacSlot& s = jac_slot_[e];
    if (s.block == 0) a_[s.step](s.i, s.c) -= jac_values[e];
    if (s.block == 1) b_[s.step](s.i, s.c) -= jac_values[e];
  }
}

bool DdpModel::Backward(double mu, const double* z, const double* lo,
                        const double* hi) {
  const int S = num_stages();
  v_x_[S - 1] = l_y_[S - 1];
  v_xx_[S - 1] = l_yy_[S - 1];
  std::vector<char> free;
  Eigen::LLT<Eigen::MatrixXd> llt;
  for (int k = S - 2; k >= 0; --k) {
    const Eigen::MatrixXd& vxx = v_xx_[k + 1];
    Eigen::VectorXd& vx = v_x_[k + 1];
    // V'_y + V'_yy (f_k, 0, 0): the gap enters through the state's columns.
    vx.noalias() += vxx.leftCols(nx_) * gap_[k];
    va_[k].noalias() = vxx * a_[k];
    vb_[k].noalias() = vxx * b_[k];
    q_y_[k] = l_y_[k];
    q_y_[k].noalias() += a_[k].transpose() * vx;
    q_v_[k].noalias() = b_[k].transpose() * vx;
    q_yy_[k] = l_yy_[k];
    q_yy_[k].noalias() += a_[k].transpose() * va_[k];
    q_vv_[k].noalias() = b_[k].transpose() * vb_[k];
    q_vv_[k].diagonal().array() += mu;
    q_vy_[k] = l_vy_[k];
    q_vy_[k].noalias() += b_[k].transpose() * va_[k];
    const int nv = static_cast<int>(v_[k].size());
    Eigen::MatrixXd& K = big_k_[k];
    if (nv > 0) {
      for (int c = 0; c < nv; ++c) {
        const int j = v_[k][c];
        lo_v_[k][c] = lo[j] - z[j];
        hi_v_[k][c] = hi[j] - z[j];
      }
      if (!BoxQp(q_vv_[k], q_v_[k], lo_v_[k], hi_v_[k], &k_[k], &free, &llt)) {
        return false;
      }
      K.setZero();
      const int nf = static_cast<int>(std::count(free.begin(), free.end(), 1));
      if (nf == nv) {
        K.noalias() = -llt.solve(q_vy_[k]);
      } else if (nf > 0) {
        Eigen::MatrixXd rhs(nf, K.cols());
        for (int a = 0, r = 0; a < nv; ++a) {
          if (free[a]) rhs.row(r++) = q_vy_[k].row(a);
        }
        rhs = -llt.solve(rhs);
        for (int a = 0, r = 0; a < nv; ++a) {
          if (free[a]) K.row(a) = rhs.row(r++);
        }
      }
    }
    // V = Q_yy + K^T Q_vv K + K^T Q_vy + Q_vy^T K and
    // v = Q_y + K^T Q_vv k + K^T Q_v + Q_vy^T k (Tassa et al. 2014, eq. (5),
    // which holds for a K that is not the unconstrained minimizer's).
    Eigen::MatrixXd& V = v_xx_[k];
    V = q_yy_[k];
    if (nv > 0) {
      V.noalias() += K.transpose() * (q_vv_[k] * K);
      V.noalias() += K.transpose() * q_vy_[k];
      V.noalias() += q_vy_[k].transpose() * K;
    }
    V = 0.5 * (V + V.transpose()).eval();
    Eigen::VectorXd& v = v_x_[k];
    v = q_y_[k];
    if (nv > 0) {
      const Eigen::VectorXd qk = q_vv_[k] * k_[k];
      v.noalias() += K.transpose() * (qk + q_v_[k]);
      v.noalias() += q_vy_[k].transpose() * k_[k];
    }
  }
  // y_0: min v_0^T dy + 1/2 dy^T (V_0 + mu I) dy over its box.
  const int ny = static_cast<int>(y_[0].size());
  Eigen::MatrixXd h0 = v_xx_[0];
  h0.diagonal().array() += mu;
  Eigen::VectorXd lo0(ny), hi0(ny);
  for (int c = 0; c < ny; ++c) {
    const int j = y_[0][c];
    lo0[c] = lo[j] - z[j];
    hi0[c] = hi[j] - z[j];
  }
  return BoxQp(h0, v_x_[0], lo0, hi0, &dy0_, &free, &llt);
}

void DdpModel::ControlStep(int k, double alpha, const Eigen::VectorXd& dy,
                           Eigen::VectorXd* dv) const {
  dv->noalias() = alpha * k_[k];
  dv->noalias() += big_k_[k] * dy;
}

void DdpModel::LinearStep(Eigen::VectorXd* dz) const {
  dz->setZero(n_);
  Eigen::VectorXd dy = dy0_, dv, next;
  for (size_t c = 0; c < y_[0].size(); ++c) (*dz)[y_[0][c]] = dy[c];
  for (int k = 0; k + 1 < num_stages(); ++k) {
    ControlStep(k, 1.0, dy, &dv);
    for (size_t c = 0; c < v_[k].size(); ++c) (*dz)[v_[k][c]] = dv[c];
    next.noalias() = a_[k] * dy;
    next.noalias() += b_[k] * dv;
    next.head(nx_) += gap_[k];
    for (int i = 0; i < nx_; ++i) (*dz)[y_[k + 1][i]] = next[i];
    dy.swap(next);
  }
}

double DdpModel::Curvature(const Eigen::VectorXd& dz) const {
  double s = 0.0;
  for (size_t e = 0; e < hess_values_.size(); ++e) {
    const int r = hess_rows_[e], c = hess_cols_[e];
    s += (r == c ? 1.0 : 2.0) * hess_values_[e] * dz[r] * dz[c];
  }
  return s;
}

double DdpModel::MaxGap() const {
  double g = 0.0;
  for (const Eigen::VectorXd& f : gap_)
    g = std::max(g, f.lpNorm<Eigen::Infinity>());
  return g;
}

void DdpModel::Costate(Eigen::VectorXd* lambda,
                       Eigen::VectorXd* reduced) const {
  const int S = num_stages();
  lambda->setZero(m_);
  *reduced = grad_;
  // d/dx_{k+1} of phi + sum_k lambda_k^T (x_{k+1} - F_k): the gradient,
  // lambda_k, and -(dF_{k+1}/dx_{k+1})^T lambda_{k+1}.
  Eigen::VectorXd lam(nx_), next = Eigen::VectorXd::Zero(nx_);
  for (int k = S - 2; k >= 0; --k) {
    for (int i = 0; i < nx_; ++i) lam[i] = -grad_[y_[k + 1][i]];
    if (k + 1 < S - 1) {
      lam.noalias() += a_[k + 1].topLeftCorner(nx_, nx_).transpose() * next;
    }
    lambda->segment(dynamics_row_[k], nx_) = lam;
    next = lam;
  }
  for (int k = 0; k + 1 < S; ++k) {
    const auto l = lambda->segment(dynamics_row_[k], nx_);
    const Eigen::VectorXd dy = -a_[k].topRows(nx_).transpose() * l;
    const Eigen::VectorXd dv = -b_[k].topRows(nx_).transpose() * l;
    for (size_t c = 0; c < y_[k].size(); ++c) (*reduced)[y_[k][c]] += dy[c];
    for (size_t c = 0; c < v_[k].size(); ++c) (*reduced)[v_[k][c]] += dv[c];
    for (int i = 0; i < nx_; ++i) (*reduced)[y_[k + 1][i]] += l[i];
  }
}

bool BoxQp(const Eigen::MatrixXd& h, const Eigen::VectorXd& q,
           const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
           Eigen::VectorXd* x, std::vector<char>* free,
           Eigen::LLT<Eigen::MatrixXd>* llt) {
  const int n = static_cast<int>(q.size());
  free->assign(n, 1);
  bool bounded = false;
  for (int i = 0; i < n; ++i) {
    bounded |= std::isfinite(lo[i]) || std::isfinite(hi[i]);
  }
  if (!bounded) {
    llt->compute(h);
    if (llt->info() != Eigen::Success) return false;
    *x = -llt->solve(q);
    return x->allFinite();
  }
  if (x->size() != n || !x->allFinite()) x->setZero(n);
  *x = x->cwiseMax(lo).cwiseMin(hi);
  auto value = [&](const Eigen::VectorXd& v) {
    return q.dot(v) + 0.5 * v.dot(h * v);
  };
  double f = value(*x);
  const double scale = std::max(1.0, q.lpNorm<Eigen::Infinity>());
  Eigen::VectorXd g(n), d(n), trial(n);
  std::vector<int> idx;
  for (int iter = 0;; ++iter) {
    g = q + h * *x;
    idx.clear();
    for (int i = 0; i < n; ++i) {
      const bool clamped =
          ((*x)[i] <= lo[i] && g[i] > 0) || ((*x)[i] >= hi[i] && g[i] < 0);
      (*free)[i] = !clamped;
      if (!clamped) idx.push_back(i);
    }
    const int nf = static_cast<int>(idx.size());
    Eigen::MatrixXd hf(nf, nf);
    Eigen::VectorXd gf(nf);
    for (int a = 0; a < nf; ++a) {
      gf[a] = g[idx[a]];
      for (int b = 0; b < nf; ++b) hf(a, b) = h(idx[a], idx[b]);
    }
    llt->compute(hf);
    if (nf > 0 && llt->info() != Eigen::Success) return false;
    if (nf == 0 || gf.lpNorm<Eigen::Infinity>() <= 1e-13 * scale ||
        iter >= 100) {
      return true;
    }
    // Newton on the free variables with the clamped ones fixed, cut along
    // the projection arc by Armijo's rule (Tassa et al., algorithm 1).
    const Eigen::VectorXd df = -llt->solve(gf);
    d.setZero();
    for (int a = 0; a < nf; ++a) d[idx[a]] = df[a];
    bool moved = false;
    for (double step = 1.0; step > 1e-12; step *= 0.6) {
      trial = (*x + step * d).cwiseMax(lo).cwiseMin(hi);
      const double ft = value(trial);
      if (ft <= f + 0.1 * g.dot(trial - *x) && ft < f) {
        x->swap(trial);
        f = ft;
        moved = true;
        break;
      }
    }
    if (!moved) return true;
  }
}

}  // namespace trajbench::solvers
