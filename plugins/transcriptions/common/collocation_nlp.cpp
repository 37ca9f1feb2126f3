#include "collocation_nlp.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>
#include <stdexcept>

namespace trajbench::collocation {

EvalStatus FillKnots(const Problem& problem, const double* z, double t0,
                     double span, const std::vector<double>& point_tau,
                     const std::vector<int>& knot_points, bool with_xdot,
                     Trajectory* out, std::string* error) {
  const ProblemInfo& info = problem.info();
  const int nx = info.nx(), nu = info.nu(), w = nx + nu;
  const int K = static_cast<int>(knot_points.size());
  Trajectory& tr = *out;
  tr = Trajectory{};
  tr.nx = nx;
  tr.nu = nu;
  tr.t.resize(K);
  tr.x.resize(K * nx);
  tr.u.resize(K * nu);
  if (with_xdot) tr.xdot.resize(K * nx);
  for (int k = 0; k < K; ++k) {
    const int p = knot_points[k];
    tr.t[k] = t0 + point_tau[p] * span;
    std::copy(z + p * w, z + p * w + nx, &tr.x[k * nx]);
    std::copy(z + p * w + nx, z + (p + 1) * w, &tr.u[k * nu]);
    if (with_xdot) {
      EvalStatus s = problem.Dynamics(tr.t[k], z + p * w, z + p * w + nx,
                                      &tr.xdot[k * nx], nullptr);
      if (s != EvalStatus::kOk) {
        *error = problem.last_error();
        return s;
      }
    }
  }
  return EvalStatus::kOk;
}

CollocationNlp::CollocationNlp(const Problem& problem, Layout layout,
                               const Trajectory& guess,
                               TrajectoryBuilder builder)
    : problem_(problem),
      info_(problem.info()),
      layout_(std::move(layout)),
      builder_(std::move(builder)) {
  nx_ = info_.nx();
  nu_ = info_.nu();
  nc_ = info_.num_path;
  w_ = nx_ + nu_;
  nz_ = w_ + 1;
  free_ = info_.free_final_time;
  const int P = layout_.num_points;
  t_index_ = free_ ? P * w_ : -1;
  t0_ = info_.initial_time;
  fixed_span_ = info_.final_time - info_.initial_time;
  const int S = static_cast<int>(layout_.sites.size());
  for (int s = 0; s < S; ++s) {
    if (layout_.sites[s].path) {
      if (layout_.sites[s].p1 >= 0) {
        throw std::logic_error("path sites must be one-point sites");
      }
      path_sites_.push_back(s);
    }
  }
  site_path_index_.assign(S, -1);
  for (size_t k = 0; k < path_sites_.size(); ++k) {
    site_path_index_[path_sites_[k]] = static_cast<int>(k);
  }
  site_rate_terms_.assign(S, {});
  for (size_t k = 0; k < layout_.rate_terms.size(); ++k) {
    site_rate_terms_[layout_.rate_terms[k].site].push_back(static_cast<int>(k));
  }
  dims_.n = P * w_ + (free_ ? 1 : 0);
  dims_.m =
      layout_.num_blocks * nx_ + static_cast<int>(path_sites_.size()) * nc_;

  // Jacobian structure: a dense nx x w block per (block, touched point).
  jac_blocks_.assign(layout_.num_blocks, {});
  for (const StateTerm& t : layout_.state_terms)
    jac_blocks_[t.block][t.point] = 0;
  for (const RateTerm& t : layout_.rate_terms) {
    const Site& s = layout_.sites[t.site];
    jac_blocks_[t.block][s.p0] = 0;
    if (s.p1 >= 0) jac_blocks_[t.block][s.p1] = 0;
  }
  int offset = 0;
  for (auto& block : jac_blocks_) {
    for (auto& [point, off] : block) {
      off = offset;
      offset += nx_ * w_;
    }
  }
  jac_t_offset_ = offset;
  if (free_) offset += layout_.num_blocks * nx_;
  jac_path_offset_ = offset;
  offset +=
      static_cast<int>(path_sites_.size()) * (nc_ * w_ + (free_ ? nc_ : 0));
  dims_.nnz_jac = offset;

  // Hessian structure: diagonal blocks (lower triangle) and the off-diagonal
  // blocks of two-point sites; then the t_f row.
  std::set<std::pair<int, int>> pairs;
  std::set<int> points;
  for (const Site& s : layout_.sites) {
    pairs.insert({s.p0, s.p0});
    points.insert(s.p0);
    if (s.p1 >= 0) {
      pairs.insert({s.p1, s.p1});
      pairs.insert({std::max(s.p0, s.p1), std::min(s.p0, s.p1)});
      points.insert(s.p1);
    }
  }
  pairs.insert({P - 1, P - 1});
  points.insert(P - 1);
  offset = 0;
  for (const auto& pr : pairs) {
    hess_blocks_[pr] = offset;
    offset += pr.first == pr.second ? w_ * (w_ + 1) / 2 : w_ * w_;
  }
  if (free_) {
    for (int p : points) {
      hess_t_offsets_[p] = offset;
      offset += w_;
    }
    hess_tt_offset_ = offset++;
  }
  dims_.nnz_hess = offset;
  site_diag_.assign(2 * S, -1);
  site_cross_.assign(S, -1);
  site_t_.assign(2 * S, -1);
  for (int s = 0; s < S; ++s) {
    const Site& site = layout_.sites[s];
    const int pts[2] = {site.p0, site.p1};
    for (int a = 0; a < 2; ++a) {
      if (pts[a] < 0) continue;
      site_diag_[2 * s + a] = HessOffset(pts[a], pts[a]);
      if (free_) site_t_[2 * s + a] = hess_t_offsets_.at(pts[a]);
    }
    if (site.p1 >= 0) {
      site_cross_[s] =
          HessOffset(std::max(site.p0, site.p1), std::min(site.p0, site.p1));
    }
  }

  // The Jacobian offsets of every state term and of both points of every
  // rate term, looked up once (not per evaluation).
  state_term_offset_.clear();
  for (const StateTerm& t : layout_.state_terms) {
    state_term_offset_.push_back(JacOffset(t.block, t.point));
  }
  rate_term_offset_.assign(2 * layout_.rate_terms.size(), -1);
  for (size_t k = 0; k < layout_.rate_terms.size(); ++k) {
    const RateTerm& t = layout_.rate_terms[k];
    const Site& site = layout_.sites[t.site];
    rate_term_offset_[2 * k] = JacOffset(t.block, site.p0);
    if (site.p1 >= 0)
      rate_term_offset_[2 * k + 1] = JacOffset(t.block, site.p1);
  }

  // Workspace.
  y_.resize(S * w_);
  ts_.resize(S);
  f_.resize(S * nx_);
  fjac_.resize(S * nx_ * nz_);
  l_.resize(S);
  lgrad_.resize(S * nz_);
  c_.resize(std::max(1, nc_));
  cjac_.resize(std::max(1, nc_ * nz_));
  h_.resize(nz_ * nz_);
  th_.resize((nx_ + 1) * (nx_ + 1));
  tg_.resize(nx_ + 1);
  m_.resize(nx_);
  psi_.resize(nz_);

  // Initial point: the guess's interpolant at every point time.
  z0_.assign(dims_.n, 0.0);
  const double g0 = guess.initial_time(), gspan = guess.final_time() - g0;
  for (int p = 0; p < P; ++p) {
    const double t = g0 + layout_.point_tau[p] * gspan;
    guess.State(t, &z0_[p * w_]);
    guess.Control(t, &z0_[p * w_ + nx_]);
  }
  if (free_) z0_[t_index_] = guess.final_time();
  for (int p : layout_.pinned_controls) {
    for (int j = 0; j < nu_; ++j) {
      double& u = z0_[p * w_ + nx_ + j];
      u = std::clamp(u, info_.u_lower[j], info_.u_upper[j]);
    }
  }
  DualWeights();
  if (!guess.duals.empty()) StartMultipliers(guess.duals, gspan);
}

void CollocationNlp::DualWeights() {
  const int S = static_cast<int>(layout_.sites.size());
  rate_row_.assign(S, -1);
  for (int s = 0; s < S; ++s) {
    if (site_rate_terms_[s].empty()) continue;
    double weight = layout_.sites[s].quad;
    if (!(weight > 0)) {
      weight = 0;
      for (int k : site_rate_terms_[s]) {
        weight += std::abs(layout_.rate_terms[k].coef);
      }
    }
    rate_row_[s] = static_cast<int>(rate_sites_.size());
    rate_sites_.push_back(s);
    rate_weight_.push_back(weight);
  }
  // Trapezoid weights of increasing normalized times.
  auto trapezoid = [](const std::vector<double>& tau, int k) {
    const int n = static_cast<int>(tau.size());
    if (n < 2) return 1.0;
    return 0.5 * (tau[std::min(k + 1, n - 1)] - tau[std::max(k - 1, 0)]);
  };
  std::vector<double> path_tau;
  for (int s : path_sites_) path_tau.push_back(layout_.sites[s].tau);
  path_weight_.clear();
  for (size_t k = 0; k < path_sites_.size(); ++k) {
    const double quad = layout_.sites[path_sites_[k]].quad;
    path_weight_.push_back(quad > 0 ? quad
                                    : trapezoid(path_tau, static_cast<int>(k)));
  }
  point_weight_.clear();
  for (int p = 0; p < layout_.num_points; ++p) {
    point_weight_.push_back(trapezoid(layout_.point_tau, p));
  }
}

bool CollocationNlp::BlocksFromRates(const std::vector<double>& b,
                                     std::vector<double>* lambda) const {
  // min ||A lambda - b|| per state component, A the rate sites' weights of
  // the blocks, by the normal equations: A is banded and well scaled (its
  // entries are the scheme's quadrature weights).
  const int R = static_cast<int>(rate_sites_.size());
  const int B = layout_.num_blocks;
  std::vector<Eigen::Triplet<double>> entries;
  for (const RateTerm& t : layout_.rate_terms) {
    entries.emplace_back(rate_row_[t.site], t.block, t.coef);
  }
  Eigen::SparseMatrix<double> A(R, B);
  A.setFromTriplets(entries.begin(), entries.end());
  Eigen::SparseMatrix<double> normal = A.transpose() * A;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(normal);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::VectorXd d = ldlt.vectorD();
  if (d.size() == 0 || !(d.minCoeff() > 1e-12 * d.cwiseAbs().maxCoeff())) {
    return false;
  }
  lambda->assign(B * nx_, 0.0);
  Eigen::VectorXd rhs(R);
  for (int i = 0; i < nx_; ++i) {
    for (int r = 0; r < R; ++r) rhs[r] = b[r * nx_ + i];
    const Eigen::VectorXd x = ldlt.solve(A.transpose() * rhs);
    for (int k = 0; k < B; ++k) (*lambda)[k * nx_ + i] = x[k];
  }
  return true;
}

void CollocationNlp::StartMultipliers(const Duals& duals, double span) {
  const int P = layout_.num_points;
  const double t0 = t0_;
  if (duals.costate.width != nx_ ||
      (nc_ > 0 && !duals.path.empty() && duals.path.width != nc_) ||
      (!duals.bounds.empty() && duals.bounds.width != w_) ||
      static_cast<int>(duals.first.size()) != w_ ||
      static_cast<int>(duals.last.size()) != w_) {
    return;
  }
  std::vector<double> b(rate_sites_.size() * nx_);
  for (size_t r = 0; r < rate_sites_.size(); ++r) {
    duals.costate.At(t0 + layout_.sites[rate_sites_[r]].tau * span,
                     &b[r * nx_]);
    for (int i = 0; i < nx_; ++i) b[r * nx_ + i] *= rate_weight_[r];
  }
  Multipliers m;
  if (!BlocksFromRates(b, &m.constraints)) return;
  m.constraints.resize(dims_.m, 0.0);
  if (nc_ > 0 && !duals.path.empty()) {
    for (size_t k = 0; k < path_sites_.size(); ++k) {
      double* nu = &m.constraints[PathRow(static_cast<int>(k))];
      duals.path.At(t0 + layout_.sites[path_sites_[k]].tau * span, nu);
      for (int j = 0; j < nc_; ++j) nu[j] *= path_weight_[k] * span;
    }
  }
  // z_upper - z_lower, split by its sign.
  std::vector<double> v(dims_.n, 0.0);
  for (int p = 1; p + 1 < P && !duals.bounds.empty(); ++p) {
    duals.bounds.At(t0 + layout_.point_tau[p] * span, &v[p * w_]);
    for (int j = 0; j < w_; ++j) v[p * w_ + j] *= point_weight_[p] * span;
  }
  std::copy(duals.first.begin(), duals.first.end(), v.begin());
  std::copy(duals.last.begin(), duals.last.end(), v.begin() + (P - 1) * w_);
  if (free_ && duals.final_time.size() == 1) v[t_index_] = duals.final_time[0];
  m.lower.resize(dims_.n);
  m.upper.resize(dims_.n);
  for (int j = 0; j < dims_.n; ++j) {
    m.lower[j] = std::max(0.0, -v[j]);
    m.upper[j] = std::max(0.0, v[j]);
  }
  m0_ = std::move(m);
}

bool CollocationNlp::InitialMultipliers(Multipliers* m) const noexcept {
  if (m0_.empty()) return false;
  try {
    *m = m0_;
  } catch (const std::bad_alloc&) {
    return false;
  }
  return true;
}

bool CollocationNlp::ToDuals(const double* z, const Multipliers& m,
                             Duals* out) const noexcept {
  const int P = layout_.num_points;
  if (static_cast<int>(m.constraints.size()) != dims_.m) return false;
  const bool bounds = static_cast<int>(m.lower.size()) == dims_.n &&
                      static_cast<int>(m.upper.size()) == dims_.n;
  try {
    const double span = Span(z);
    // m_s per rate site, then p = m_s / weight.
    const int R = static_cast<int>(rate_sites_.size());
    std::vector<double> rates(R * nx_, 0.0);
    for (const RateTerm& t : layout_.rate_terms) {
      double* ms = &rates[rate_row_[t.site] * nx_];
      for (int i = 0; i < nx_; ++i) {
        ms[i] += t.coef * m.constraints[t.block * nx_ + i];
      }
    }
    // Only a map that a new NLP can invert is worth giving.
    std::vector<double> check;
    if (!BlocksFromRates(rates, &check)) return false;
    Duals d;
    // The series in time order (sites need not be).
    auto series = [&](int width, const std::vector<double>& tau,
                      const std::vector<double>& values, DualSeries* to) {
      std::vector<int> order(tau.size());
      std::iota(order.begin(), order.end(), 0);
      std::stable_sort(order.begin(), order.end(),
                       [&](int a, int b) { return tau[a] < tau[b]; });
      to->width = width;
      for (int k : order) {
        to->t.push_back(t0_ + tau[k] * span);
        to->values.insert(to->values.end(), values.begin() + k * width,
                          values.begin() + (k + 1) * width);
      }
    };
    std::vector<double> tau;
    for (int r = 0; r < R; ++r) {
      tau.push_back(layout_.sites[rate_sites_[r]].tau);
      for (int i = 0; i < nx_; ++i) rates[r * nx_ + i] /= rate_weight_[r];
    }
    series(nx_, tau, rates, &d.costate);
    if (nc_ > 0) {
      tau.clear();
      std::vector<double> nu;
      for (size_t k = 0; k < path_sites_.size(); ++k) {
        tau.push_back(layout_.sites[path_sites_[k]].tau);
        for (int j = 0; j < nc_; ++j) {
          nu.push_back(m.constraints[PathRow(static_cast<int>(k)) + j] /
                       (path_weight_[k] * span));
        }
      }
      series(nc_, tau, nu, &d.path);
    }
    auto net = [&](int j) { return bounds ? m.upper[j] - m.lower[j] : 0.0; };
    tau.clear();
    std::vector<double> v;
    for (int p = 1; p + 1 < P; ++p) {
      tau.push_back(layout_.point_tau[p]);
      for (int j = 0; j < w_; ++j) {
        v.push_back(net(p * w_ + j) / (point_weight_[p] * span));
      }
    }
    series(w_, tau, v, &d.bounds);
    for (int j = 0; j < w_; ++j) {
      d.first.push_back(net(j));
      d.last.push_back(net((P - 1) * w_ + j));
    }
    if (free_) d.final_time.push_back(net(t_index_));
    *out = std::move(d);
    return true;
  } catch (const std::exception&) {
    return false;
  }
}

double CollocationNlp::Span(const double* z) const {
  return free_ ? z[t_index_] - t0_ : fixed_span_;
}

int CollocationNlp::PathRow(int k) const {
  return layout_.num_blocks * nx_ + k * nc_;
}

int CollocationNlp::JacOffset(int r, int p) const {
  return jac_blocks_[r].at(p);
}

int CollocationNlp::HessOffset(int hi, int lo) const {
  return hess_blocks_.at({hi, lo});
}

void CollocationNlp::SiteInput(const double* z, int s, double span) {
  const Site& site = layout_.sites[s];
  double* y = &y_[s * w_];
  for (int j = 0; j < w_; ++j) y[j] = site.a0 * z[site.p0 * w_ + j];
  if (site.p1 >= 0) {
    for (int j = 0; j < w_; ++j) y[j] += site.a1 * z[site.p1 * w_ + j];
  }
  ts_[s] = t0_ + site.tau * span;
}

EvalStatus CollocationNlp::Fail(EvalStatus s) {
  error_ = problem_.last_error();
  return s;
}

EvalStatus CollocationNlp::EvalSites(const double* z, bool derivatives) {
  const double span = Span(z);
  for (size_t s = 0; s < layout_.sites.size(); ++s) {
    SiteInput(z, static_cast<int>(s), span);
    const double* y = &y_[s * w_];
    EvalStatus st =
        problem_.Dynamics(ts_[s], y, y + nx_, &f_[s * nx_],
                          derivatives ? &fjac_[s * nx_ * nz_] : nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
    l_[s] = 0;
    if (layout_.sites[s].quad != 0.0) {
      st = problem_.RunningCost(ts_[s], y, y + nx_, &l_[s],
                                derivatives ? &lgrad_[s * nz_] : nullptr);
      if (st != EvalStatus::kOk) return Fail(st);
    } else if (derivatives) {
      std::fill(&lgrad_[s * nz_], &lgrad_[s * nz_] + nz_, 0.0);
    }
  }
  return EvalStatus::kOk;
}

void CollocationNlp::Bounds(double* zl, double* zu, double* gl,
                            double* gu) const noexcept {
  const int P = layout_.num_points;
  for (int p = 0; p < P; ++p) {
    for (int i = 0; i < nx_; ++i) {
      PointStateBounds(info_, i, p == 0, p == P - 1, &zl[p * w_ + i],
                       &zu[p * w_ + i]);
    }
    for (int j = 0; j < nu_; ++j) {
      zl[p * w_ + nx_ + j] = info_.u_lower[j];
      zu[p * w_ + nx_ + j] = info_.u_upper[j];
    }
  }
  for (int p : layout_.pinned_controls) {
    for (int j = 0; j < nu_; ++j) {
      zl[p * w_ + nx_ + j] = zu[p * w_ + nx_ + j] = z0_[p * w_ + nx_ + j];
    }
  }
  if (free_) {
    zl[t_index_] = info_.final_time_min;
    zu[t_index_] = info_.final_time_max;
  }
  const int defects = layout_.num_blocks * nx_;
  std::fill(gl, gl + defects, 0.0);
  std::fill(gu, gu + defects, 0.0);
  std::fill(gl + defects, gl + dims_.m, -kInfinity);
  std::fill(gu + defects, gu + dims_.m, 0.0);
}

void CollocationNlp::InitialPoint(double* z) const noexcept {
  std::copy(z0_.begin(), z0_.end(), z);
}

void CollocationNlp::JacobianStructure(int* rows, int* cols) const noexcept {
  for (int r = 0; r < layout_.num_blocks; ++r) {
    for (const auto& [p, off] : jac_blocks_[r]) {
      for (int i = 0; i < nx_; ++i) {
        for (int j = 0; j < w_; ++j) {
          rows[off + i * w_ + j] = r * nx_ + i;
          cols[off + i * w_ + j] = p * w_ + j;
        }
      }
    }
  }
  if (free_) {
    for (int row = 0; row < layout_.num_blocks * nx_; ++row) {
      rows[jac_t_offset_ + row] = row;
      cols[jac_t_offset_ + row] = t_index_;
    }
  }
  int e = jac_path_offset_;
  for (size_t k = 0; k < path_sites_.size(); ++k) {
    const int p = layout_.sites[path_sites_[k]].p0;
    for (int r = 0; r < nc_; ++r) {
      for (int j = 0; j < w_; ++j) {
        rows[e] = PathRow(static_cast<int>(k)) + r;
        cols[e++] = p * w_ + j;
      }
    }
    for (int r = 0; r < nc_ && free_; ++r) {
      rows[e] = PathRow(static_cast<int>(k)) + r;
      cols[e++] = t_index_;
    }
  }
}

void CollocationNlp::HessianStructure(int* rows, int* cols) const noexcept {
  for (const auto& [pr, off] : hess_blocks_) {
    const auto [hi, lo] = pr;
    int e = off;
    for (int r = 0; r < w_; ++r) {
      for (int c = 0; c < (hi == lo ? r + 1 : w_); ++c) {
        rows[e] = hi * w_ + r;
        cols[e++] = lo * w_ + c;
      }
    }
  }
  for (const auto& [p, off] : hess_t_offsets_) {
    for (int j = 0; j < w_; ++j) {
      rows[off + j] = t_index_;
      cols[off + j] = p * w_ + j;
    }
  }
  if (free_) {
    rows[hess_tt_offset_] = t_index_;
    cols[hess_tt_offset_] = t_index_;
  }
}

EvalStatus CollocationNlp::EvalF(const double* z, double* f) noexcept {
  const double span = Span(z);
  double sum = 0;
  for (size_t s = 0; s < layout_.sites.size(); ++s) {
    if (layout_.sites[s].quad == 0.0) continue;
    SiteInput(z, static_cast<int>(s), span);
    const double* y = &y_[s * w_];
    double l;
    EvalStatus st = problem_.RunningCost(ts_[s], y, y + nx_, &l, nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
    sum += layout_.sites[s].quad * l;
  }
  double phi;
  const int last = layout_.num_points - 1;
  EvalStatus st =
      problem_.TerminalCost(t0_ + span, z + last * w_, &phi, nullptr);
  if (st != EvalStatus::kOk) return Fail(st);
  *f = span * sum + phi;
  return EvalStatus::kOk;
}

EvalStatus CollocationNlp::EvalGradF(const double* z, double* g) noexcept {
  const double span = Span(z);
  std::fill(g, g + dims_.n, 0.0);
  for (size_t s = 0; s < layout_.sites.size(); ++s) {
    const Site& site = layout_.sites[s];
    if (site.quad == 0.0) continue;
    SiteInput(z, static_cast<int>(s), span);
    const double* y = &y_[s * w_];
    double l;
    EvalStatus st = problem_.RunningCost(ts_[s], y, y + nx_, &l, psi_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    const double coef = span * site.quad;
    for (int j = 0; j < w_; ++j)
      g[site.p0 * w_ + j] += coef * site.a0 * psi_[j];
    if (site.p1 >= 0) {
      for (int j = 0; j < w_; ++j)
        g[site.p1 * w_ + j] += coef * site.a1 * psi_[j];
    }
    if (free_) g[t_index_] += site.quad * (l + span * site.tau * psi_[w_]);
  }
  double phi;
  const int last = layout_.num_points - 1;
  EvalStatus st =
      problem_.TerminalCost(t0_ + span, z + last * w_, &phi, tg_.data());
  if (st != EvalStatus::kOk) return Fail(st);
  for (int i = 0; i < nx_; ++i) g[last * w_ + i] += tg_[i];
  if (free_) g[t_index_] += tg_[nx_];
  return EvalStatus::kOk;
}

EvalStatus CollocationNlp::EvalG(const double* z, double* g) noexcept {
  EvalStatus st = EvalSites(z, false);
  if (st != EvalStatus::kOk) return st;
  const double span = Span(z);
  std::fill(g, g + layout_.num_blocks * nx_, 0.0);
  for (const StateTerm& t : layout_.state_terms) {
    for (int i = 0; i < nx_; ++i)
      g[t.block * nx_ + i] += t.coef * z[t.point * w_ + i];
  }
  for (const RateTerm& t : layout_.rate_terms) {
    for (int i = 0; i < nx_; ++i) {
      g[t.block * nx_ + i] += span * t.coef * f_[t.site * nx_ + i];
    }
  }
  for (size_t k = 0; k < path_sites_.size(); ++k) {
    const int s = path_sites_[k];
    const double* y = &y_[s * w_];
    st = problem_.PathConstraints(ts_[s], y, y + nx_,
                                  g + PathRow(static_cast<int>(k)), nullptr);
    if (st != EvalStatus::kOk) return Fail(st);
  }
  return EvalStatus::kOk;
}

EvalStatus CollocationNlp::EvalJacobian(const double* z, double* v) noexcept {
  EvalStatus st = EvalSites(z, true);
  if (st != EvalStatus::kOk) return st;
  const double span = Span(z);
  std::fill(v, v + dims_.nnz_jac, 0.0);
  for (size_t k = 0; k < layout_.state_terms.size(); ++k) {
    const int off = state_term_offset_[k];
    const double coef = layout_.state_terms[k].coef;
    for (int i = 0; i < nx_; ++i) v[off + i * w_ + i] += coef;
  }
  for (size_t k = 0; k < layout_.rate_terms.size(); ++k) {
    const RateTerm& t = layout_.rate_terms[k];
    const Site& site = layout_.sites[t.site];
    const double* J = &fjac_[t.site * nx_ * nz_];
    for (int which = 0; which < 2; ++which) {
      const int off = rate_term_offset_[2 * k + which];
      if (off < 0) continue;
      const double a = (which == 0 ? site.a0 : site.a1) * span * t.coef;
      for (int i = 0; i < nx_; ++i) {
        for (int j = 0; j < w_; ++j) v[off + i * w_ + j] += a * J[i * nz_ + j];
      }
    }
    if (free_) {
      // d(S coef f(t_0 + tau S, y))/dS = coef (f + S tau df/dt).
      for (int i = 0; i < nx_; ++i) {
        v[jac_t_offset_ + t.block * nx_ + i] +=
            t.coef * (f_[t.site * nx_ + i] + span * site.tau * J[i * nz_ + w_]);
      }
    }
  }
  int e = jac_path_offset_;
  for (size_t k = 0; k < path_sites_.size(); ++k) {
    const int s = path_sites_[k];
    const double* y = &y_[s * w_];
    st = problem_.PathConstraints(ts_[s], y, y + nx_, c_.data(), cjac_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    for (int r = 0; r < nc_; ++r) {
      for (int j = 0; j < w_; ++j) v[e++] = cjac_[r * nz_ + j];
    }
    for (int r = 0; r < nc_ && free_; ++r) {
      v[e++] = layout_.sites[s].tau * cjac_[r * nz_ + w_];
    }
  }
  return EvalStatus::kOk;
}

EvalStatus CollocationNlp::EvalHessian(const double* z, double sigma,
                                       const double* lambda,
                                       double* v) noexcept {
  const double span = Span(z);
  if (free_) {
    EvalStatus st = EvalSites(z, true);
    if (st != EvalStatus::kOk) return st;
  }
  std::fill(v, v + dims_.nnz_hess, 0.0);
  std::vector<double>& mu = m_;  // Per-site weights, built per site below.
  for (size_t s = 0; s < layout_.sites.size(); ++s) {
    const Site& site = layout_.sites[s];
    SiteInput(z, static_cast<int>(s), span);
    // m_s = sum over rate terms of this site of coef * lambda_block.
    std::fill(mu.begin(), mu.end(), 0.0);
    for (int k : site_rate_terms_[s]) {
      const RateTerm& t = layout_.rate_terms[k];
      for (int i = 0; i < nx_; ++i) mu[i] += t.coef * lambda[t.block * nx_ + i];
    }
    // The point Hessian takes S m_s and sigma S quad_s.
    for (int i = 0; i < nx_; ++i) psi_[i] = span * mu[i];
    const double* y = &y_[s * w_];
    const int k = site_path_index_[s];
    const double* nu = k >= 0 ? lambda + PathRow(k) : nullptr;
    EvalStatus st =
        problem_.PointHessian(ts_[s], y, y + nx_, psi_.data(),
                              sigma * span * site.quad, nu, h_.data());
    if (st != EvalStatus::kOk) return Fail(st);
    auto H = [&](int r, int c) { return h_[c * nz_ + r]; };
    const int pts[2] = {site.p0, site.p1};
    const double as[2] = {site.a0, site.a1};
    for (int a = 0; a < 2; ++a) {
      if (pts[a] < 0) continue;
      const int off = site_diag_[2 * s + a];
      const double aa = as[a] * as[a];
      int e = off;
      for (int r = 0; r < w_; ++r) {
        for (int c = 0; c <= r; ++c) v[e++] += aa * H(r, c);
      }
    }
    if (site.p1 >= 0) {
      const int off = site_cross_[s];
      const double ab = site.a0 * site.a1;
      for (int r = 0; r < w_; ++r) {
        for (int c = 0; c < w_; ++c) v[off + r * w_ + c] += ab * H(r, c);
      }
    }
    if (free_) {
      // psi per unit S and its gradient in (y, t).
      const double* J = &fjac_[s * nx_ * nz_];
      const double wl = sigma * site.quad;
      double psi_t = wl * lgrad_[s * nz_ + w_];
      for (int i = 0; i < nx_; ++i) psi_t += mu[i] * J[i * nz_ + w_];
      for (int a = 0; a < 2; ++a) {
        if (pts[a] < 0) continue;
        const int off = site_t_[2 * s + a];
        for (int j = 0; j < w_; ++j) {
          double psi_y = wl * lgrad_[s * nz_ + j];
          for (int i = 0; i < nx_; ++i) psi_y += mu[i] * J[i * nz_ + j];
          v[off + j] += as[a] * (psi_y + site.tau * H(j, w_));
        }
      }
      v[hess_tt_offset_] +=
          2 * site.tau * psi_t + site.tau * site.tau * H(w_, w_);
    }
  }
  // sigma * Phi(t_f, x_{P-1}).
  const int last = layout_.num_points - 1;
  EvalStatus st =
      problem_.TerminalHessian(t0_ + span, z + last * w_, sigma, th_.data());
  if (st != EvalStatus::kOk) return Fail(st);
  auto TH = [&](int r, int c) { return th_[c * (nx_ + 1) + r]; };
  int e = HessOffset(last, last);
  for (int r = 0; r < w_; ++r) {
    for (int c = 0; c <= r; ++c, ++e) {
      if (r < nx_ && c < nx_) v[e] += TH(r, c);
    }
  }
  if (free_) {
    const int off = hess_t_offsets_.at(last);
    for (int j = 0; j < nx_; ++j) v[off + j] += TH(nx_, j);
    v[hess_tt_offset_] += TH(nx_, nx_);
  }
  return EvalStatus::kOk;
}

EvalStatus CollocationNlp::ToTrajectory(const double* z,
                                        Trajectory* out) const noexcept {
  try {
    return builder_(problem_, z, t0_, Span(z), out, &error_);
  } catch (const std::exception& e) {
    error_ = e.what();
    return EvalStatus::kFatal;
  }
}

}  // namespace trajbench::collocation
