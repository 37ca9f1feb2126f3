// fddp: the feasibility-driven DDP of Crocoddyl (Mastalli et al., ICRA
// 2020) with Box-DDP's control bounds (Tassa, Mansard and Todorov, ICRA
// 2014), as the inner solver of the augmented Lagrangian loop of
// plugins/solvers/common/augmented_lagrangian.h (the arrangement of ALTRO:
// Howell, Jackson and Manchester, IROS 2019), on NLPs whose stage view
// declares explicit dynamics (multiple shooting's continuity rows).
//
// The dynamics rows stay with the DDP; every other row, and the bounds of
// the states x_k (k >= 1, which the rollout defines), enter the augmented
// Lagrangian phi. Each inner iteration:
//   1. the model of ddp_model.h at z: phi's gradient and Hessian (the
//      Gauss-Newton part hess f + rho J_A^T J_A, or with every constraint's
//      curvature, the dynamics' weighted by the costate of the adjoint
//      equations at z: the SQP view of full DDP, which weights them by
//      V'_x of the new backward pass instead), the dynamics' Jacobians and
//      gaps;
//   2. the backward pass with regularization mu on Q_vv (multiplied by
//      regularization_factor until every box QP is positive definite);
//   3. the forward pass of FDDP, for alpha = 1, 1/2, ...:
//        v_k = P(v_k + alpha k_k + K_k (y_k' - y_k)),
//        x_{k+1}' = F_k(y_k', v_k') - (1 - alpha) f_k,
//      accepted by Crocoddyl's test on the actual decrease of phi against
//      the model's, -(alpha g^T d + alpha^2/2 d^T H d) with d the linear
//      model's step: a decrease of at least th_acceptstep of it when the
//      model expects one, else (the gaps cost more than they save) an
//      increase of at most th_acceptnegstep times the expected;
//   4. mu divided by 10 (down to its minimum) after a step longer than 1/2,
//      multiplied by 10 after one of at most 1/100 (Crocoddyl's schedule).
// It stops when the projected gradient of the Lagrangian phi + lambda^T
// g_dyn (lambda the costate) and the largest gap are at most the
// subproblem's tolerance omega; the outer loop's measures take the gaps
// and the costate in (al::InnerSolver::AddKeptConstraints).
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "augmented_lagrangian.h"
#include "ddp_model.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

// The NLP without its dynamics rows, with the bounds of the states the
// dynamics define as rows g = z_j of their own: what the augmented
// Lagrangian sees. It keeps the inner NLP's g and Jacobian of its last
// evaluations (the model needs the dynamics rows), and weights the
// dynamics rows' curvature in its Hessian by the multipliers it is given.
class WithoutDynamics final : public Nlp {
 public:
  WithoutDynamics(Nlp& inner, const StageView& view)
      : inner_(inner), full_(inner.dims()) {
    const int n = full_.n, m = full_.m;
    z_l_.resize(n);
    z_u_.resize(n);
    g_l_.resize(m);
    g_u_.resize(m);
    inner_.Bounds(z_l_.data(), z_u_.data(), g_l_.data(), g_u_.data());
    std::vector<char> dynamic(m, 0);
    for (int r0 : view.dynamics_row) {
      for (int i = 0; i < view.num_states; ++i) dynamic[r0 + i] = 1;
    }
    std::vector<int> row_of(m, -1);
    for (int r = 0; r < m; ++r) {
      if (!dynamic[r]) {
        row_of[r] = static_cast<int>(kept_rows_.size());
        kept_rows_.push_back(r);
      }
    }
    for (int k = 1; k < view.num_stages(); ++k) {
      for (int i = 0; i < view.num_states; ++i) {
        const int j = view.var_begin[k] + i;
        if (std::isfinite(z_l_[j]) || std::isfinite(z_u_[j])) {
          state_rows_.push_back(j);
        }
      }
    }
    jac_rows_full_.resize(full_.nnz_jac);
    jac_cols_full_.resize(full_.nnz_jac);
    inner_.JacobianStructure(jac_rows_full_.data(), jac_cols_full_.data());
    for (int e = 0; e < full_.nnz_jac; ++e) {
      if (row_of[jac_rows_full_[e]] >= 0) kept_entries_.push_back(e);
    }
    const int mk = static_cast<int>(kept_rows_.size());
    dims_ = {n, mk + static_cast<int>(state_rows_.size()),
             static_cast<int>(kept_entries_.size() + state_rows_.size()),
             full_.nnz_hess};
    rows_.reserve(dims_.nnz_jac);
    cols_.reserve(dims_.nnz_jac);
    for (int e : kept_entries_) {
      rows_.push_back(row_of[jac_rows_full_[e]]);
      cols_.push_back(jac_cols_full_[e]);
    }
    for (size_t t = 0; t < state_rows_.size(); ++t) {
      rows_.push_back(mk + static_cast<int>(t));
      cols_.push_back(state_rows_[t]);
    }
    g_full_.assign(m, 0.0);
    jac_full_.assign(full_.nnz_jac, 0.0);
    lambda_full_.assign(m, 0.0);
    dynamics_lambda_.assign(m, 0.0);
  }

  NlpDims dims() const noexcept override { return dims_; }
  void Bounds(double* z_l, double* z_u, double* g_l,
              double* g_u) const noexcept override {
    std::copy(z_l_.begin(), z_l_.end(), z_l);
    std::copy(z_u_.begin(), z_u_.end(), z_u);
    const int mk = static_cast<int>(kept_rows_.size());
    for (int r = 0; r < mk; ++r) {
      g_l[r] = g_l_[kept_rows_[r]];
      g_u[r] = g_u_[kept_rows_[r]];
    }
    const double inf = std::numeric_limits<double>::infinity();
    for (size_t t = 0; t < state_rows_.size(); ++t) {
      const int j = state_rows_[t];
      g_l[mk + t] = z_l_[j];
      g_u[mk + t] = z_u_[j];
      z_l[j] = -inf;
      z_u[j] = inf;
    }
  }
  void InitialPoint(double* z) const noexcept override {
    inner_.InitialPoint(z);
  }
  void JacobianStructure(int* rows, int* cols) const noexcept override {
    std::copy(rows_.begin(), rows_.end(), rows);
    std::copy(cols_.begin(), cols_.end(), cols);
  }
  bool has_hessian() const noexcept override { return inner_.has_hessian(); }
  void HessianStructure(int* rows, int* cols) const noexcept override {
    inner_.HessianStructure(rows, cols);
  }
  EvalStatus EvalF(const double* z, double* f) noexcept override {
    return inner_.EvalF(z, f);
  }
  EvalStatus EvalGradF(const double* z, double* grad) noexcept override {
    return inner_.EvalGradF(z, grad);
  }
  EvalStatus EvalG(const double* z, double* g) noexcept override {
    const EvalStatus s = FullG(z);
    if (s != EvalStatus::kOk) return s;
    const int mk = static_cast<int>(kept_rows_.size());
    for (int r = 0; r < mk; ++r) g[r] = g_full_[kept_rows_[r]];
    for (size_t t = 0; t < state_rows_.size(); ++t) {
      g[mk + t] = z[state_rows_[t]];
    }
    return s;
  }
  EvalStatus EvalJacobian(const double* z, double* values) noexcept override {
    const EvalStatus s = FullJacobian(z);
    if (s != EvalStatus::kOk) return s;
    const int ke = static_cast<int>(kept_entries_.size());
    for (int e = 0; e < ke; ++e) values[e] = jac_full_[kept_entries_[e]];
    std::fill(values + ke, values + dims_.nnz_jac, 1.0);
    return s;
  }
  EvalStatus EvalHessian(const double* z, double obj_factor,
                         const double* lambda,
                         double* values) noexcept override {
    lambda_full_ = dynamics_lambda_;
    for (size_t r = 0; r < kept_rows_.size(); ++r) {
      lambda_full_[kept_rows_[r]] = lambda[r];
    }
    return inner_.EvalHessian(z, obj_factor, lambda_full_.data(), values);
  }
  const char* last_error() const noexcept override {
    return inner_.last_error();
  }

  // The inner NLP's g and Jacobian at z, into full_g() and
  // full_jacobian(); evaluated only if the last evaluation was elsewhere
  // (the augmented Lagrangian evaluates them only when it has rows).
  EvalStatus FullG(const double* z) {
    if (g_valid_ && std::equal(z, z + full_.n, g_at_.begin())) {
      return EvalStatus::kOk;
    }
    g_valid_ = false;
    const EvalStatus s = inner_.EvalG(z, g_full_.data());
    if (s != EvalStatus::kOk) return s;
    g_at_.assign(z, z + full_.n);
    g_valid_ = true;
    return s;
  }
  EvalStatus FullJacobian(const double* z) {
    if (jac_valid_ && std::equal(z, z + full_.n, jac_at_.begin())) {
      return EvalStatus::kOk;
    }
    jac_valid_ = false;
    const EvalStatus s = inner_.EvalJacobian(z, jac_full_.data());
    if (s != EvalStatus::kOk) return s;
    jac_at_.assign(z, z + full_.n);
    jac_valid_ = true;
    return s;
  }

  // The inner NLP's multipliers (kkt.h's convention) from those of this
  // NLP's rows (row_mu), the dynamics rows' (costate: m entries of the
  // inner rows, read on the dynamics rows) and the gradient of the
  // Lagrangian at z, whose sign at an active bound gives its multiplier; a
  // state bound's row multiplier is that bound's.
  void InnerMultipliers(const Eigen::VectorXd& row_mu,
                        const Eigen::VectorXd& costate,
                        const Eigen::VectorXd& gradient,
                        const std::vector<double>& z, Multipliers* m) const {
    const int n = full_.n;
    m->constraints.assign(costate.data(), costate.data() + full_.m);
    m->lower.assign(n, 0.0);
    m->upper.assign(n, 0.0);
    const int mk = static_cast<int>(kept_rows_.size());
    for (int r = 0; r < mk; ++r) m->constraints[kept_rows_[r]] = row_mu[r];
    for (int j = 0; j < n; ++j) {
      const double tol = 1e-12 * std::max(1.0, std::abs(z[j]));
      if (z[j] <= z_l_[j] + tol) m->lower[j] = std::max(0.0, gradient[j]);
      if (z[j] >= z_u_[j] - tol) m->upper[j] = std::max(0.0, -gradient[j]);
    }
    for (size_t t = 0; t < state_rows_.size(); ++t) {
      const double mu = row_mu[mk + static_cast<int>(t)];
      m->lower[state_rows_[t]] = std::max(0.0, -mu);
      m->upper[state_rows_[t]] = std::max(0.0, mu);
    }
  }

  Nlp& inner() { return inner_; }
  const NlpDims& full_dims() const { return full_; }
  const std::vector<int>& full_jac_rows() const { return jac_rows_full_; }
  const std::vector<int>& full_jac_cols() const { return jac_cols_full_; }
  // The inner NLP's g and Jacobian values of the last EvalG, EvalJacobian.
  const std::vector<double>& full_g() const { return g_full_; }
  const std::vector<double>& full_jacobian() const { return jac_full_; }
  // The dynamics rows' multipliers in the Hessian (m entries of the inner
  // NLP's rows; only the dynamics rows' are read).
  void SetDynamicsMultipliers(const Eigen::VectorXd& lambda) {
    for (size_t r = 0; r < dynamics_lambda_.size(); ++r) {
      dynamics_lambda_[r] = lambda[r];
    }
  }

 private:
  Nlp& inner_;
  NlpDims full_, dims_;
  std::vector<double> z_l_, z_u_, g_l_, g_u_;
  std::vector<int> kept_rows_, state_rows_, kept_entries_;
  std::vector<int> jac_rows_full_, jac_cols_full_, rows_, cols_;
  std::vector<double> g_full_, jac_full_, lambda_full_, dynamics_lambda_;
  std::vector<double> g_at_, jac_at_;  // Where g_full_, jac_full_ are.
  bool g_valid_ = false, jac_valid_ = false;
};

struct DdpSettings {
  bool exact = true;
  double mu_init = 1e-9, mu_min = 1e-9, mu_max = 1e9, mu_factor = 10;
  double accept_step = 0.1, accept_negative_step = 2;
  int line_search_steps = 10;
  // The gaps must close to this too: the outer loop's test on them is the
  // feasibility tolerance, not the subproblem's omega.
  double feasibility_tolerance = 1e-9;
};

class DdpInner final : public al::InnerSolver {
 public:
  DdpInner(WithoutDynamics& nlp, solvers::DdpModel& model, const DdpSettings& s,
           std::vector<IterationRecord>* history)
      : nlp_(nlp), model_(model), s_(s), history_(history), mu_(s.mu_init) {}

  al::InnerResult Minimize(al::Subproblem& sp, Eigen::VectorXd* z, double omega,
                           int max_iterations,
                           const al::Deadline& deadline) override {
    al::InnerResult r;
    const int n = sp.n();
    if (h_.size() == 0) h_ = sp.hessian_pattern();
    grad_.resize(n);
    trial_.resize(n);
    const Eigen::VectorXd& lo = sp.lower();
    const Eigen::VectorXd& hi = sp.upper();
    auto fail = [&](EvalStatus s, std::string message) {
      r.stop = s == EvalStatus::kFatal ? al::InnerStop::kFatal
                                       : al::InnerStop::kEvalError;
      r.message = std::move(message);
      return r;
    };
    double phi = 0.0, alpha = 0.0;
    EvalStatus s = sp.Gradient(z->data(), &phi, grad_.data());
    if (s != EvalStatus::kOk) return fail(s, sp.error());
    for (;;) {
      s = Derivatives(z->data());
      if (s != EvalStatus::kOk) return fail(s, nlp_.last_error());
      model_.Load(grad_.data(), nullptr, nlp_.full_jacobian().data(),
                  nlp_.full_g().data());
      model_.Costate(&lambda_, &reduced_);
      const double pg = al::ProjectedGradientNorm(*z, reduced_, lo, hi);
      const double gap = model_.MaxGap();
      history_->push_back(
          {steps_, sp.objective(), gap, pg, 0.0, alpha, 0.0, mu_});
      if (al::InnerStops(
              pg <= omega && gap <= std::min(omega, s_.feasibility_tolerance),
              max_iterations, deadline, &r))
        return r;
      // The model: phi's Hessian with the constraints' curvature (the
      // dynamics' weighted by the costate) or without.
      auto load = [&](bool exact) {
        if (!exact) lambda_.setZero();
        nlp_.SetDynamicsMultipliers(lambda_);
        const EvalStatus hs = sp.Hessian(z->data(), exact, &h_);
        if (hs == EvalStatus::kOk) {
          model_.Load(grad_.data(), h_.valuePtr(), nlp_.full_jacobian().data(),
                      nlp_.full_g().data());
        }
        return hs;
      };
      bool exact = s_.exact;
      s = load(exact);
      if (s != EvalStatus::kOk) return fail(s, sp.error());
      // Backward and forward passes until a step is accepted, mu raised
      // after each failure. Far from a solution the exact model can be so
      // indefinite (the dynamics' curvature times a large costate, grown
      // through unstable dynamics) that no mu up to mu_max makes every
      // Q_vv positive definite; that iteration then takes the Gauss-Newton
      // model, whose Hessian is positive semidefinite where hess f is.
      bool accepted = false;
      while (!accepted) {
        while (!model_.Backward(mu_, z->data(), lo.data(), hi.data())) {
          if (RaiseMu()) continue;
          if (!exact) {
            return Stalled(&r, "no regularization up to " +
                                   al::FormatDouble(s_.mu_max) +
                                   " made Q_vv positive definite");
          }
          exact = false;
          mu_ = s_.mu_init;
          // Line searches since the model was made evaluated phi and g
          // elsewhere: the Gauss-Newton model is made at z again.
          s = sp.Gradient(z->data(), &phi, grad_.data());
          if (s == EvalStatus::kOk) s = Derivatives(z->data());
          if (s == EvalStatus::kOk) s = load(exact);
          if (s != EvalStatus::kOk) return fail(s, sp.error());
        }
        model_.LinearStep(&dz_);
        const double d1 = grad_.dot(dz_), d2 = model_.Curvature(dz_);
        alpha = 1.0;
        for (int t = 0; t < s_.line_search_steps; ++t, alpha *= 0.5) {
          s = Rollout(alpha, *z, lo, hi);
          if (s == EvalStatus::kFatal) {
            return fail(s, std::string("dynamics: ") + nlp_.last_error());
          }
          double phi_t = 0.0;
          if (s == EvalStatus::kOk) s = sp.Value(trial_.data(), &phi_t);
          if (s == EvalStatus::kFatal) return fail(s, sp.error());
          if (s != EvalStatus::kOk) continue;
          const double dv = phi - phi_t;
          const double expected = -(alpha * d1 + 0.5 * alpha * alpha * d2);
          const double roundoff = 1e3 * std::numeric_limits<double>::epsilon() *
                                  std::max(1.0, std::abs(phi));
          if (expected >= 0
                  ? dv >= s_.accept_step * expected
                  : (gap > 0 && dv >= s_.accept_negative_step * expected)) {
            accepted = true;
          } else if (std::abs(dv) <= roundoff &&
                     std::abs(expected) <= roundoff) {
            // Both at roundoff, where phi cannot tell: the step is taken
            // (it closes gaps, and Newton-like steps still reduce the
            // gradient), at most five times in a row.
            if (++roundoff_steps_ > 5) {
              roundoff_steps_ = 0;
              return Stalled(&r,
                             "five steps in a row changed phi by less "
                             "than its roundoff");
            }
            accepted = true;
            break;
          }
          if (accepted) {
            roundoff_steps_ = 0;
            break;
          }
        }
        if (!accepted && !RaiseMu()) {
          return Stalled(&r, "no step decreased the augmented Lagrangian");
        }
      }
      z->swap(trial_);
      ++r.iterations;
      ++steps_;
      if (alpha > 0.5) mu_ = std::max(mu_ / s_.mu_factor, s_.mu_min);
      if (alpha <= 0.01) mu_ = std::min(mu_ * s_.mu_factor, s_.mu_max);
      s = sp.Gradient(z->data(), &phi, grad_.data());
      if (s != EvalStatus::kOk) return fail(s, sp.error());
    }
  }

  double AddKeptConstraints(const al::Subproblem& sp, const Eigen::VectorXd& z,
                            Eigen::VectorXd* grad) override {
    final_z_.resize(0);
    if (Derivatives(z.data()) != EvalStatus::kOk) {
      return std::numeric_limits<double>::infinity();
    }
    model_.Load(grad->data(), nullptr, nlp_.full_jacobian().data(),
                nlp_.full_g().data());
    model_.Costate(&lambda_, &reduced_);
    *grad = reduced_;
    // The multipliers of this point, for the result if it is the last.
    final_z_ = z;
    final_mu_ = sp.mu();
    final_costate_ = lambda_;
    final_gradient_ = reduced_;
    return model_.MaxGap();
  }

  // The inner NLP's multipliers at `z` if it is where AddKeptConstraints
  // was called last (else false): the augmented Lagrangian's first-order
  // estimates on the other rows, the costate on the dynamics rows, and on
  // the bounds the Lagrangian's gradient where it pushes against them.
  bool FinalMultipliers(const std::vector<double>& z, Multipliers* m) const {
    if (final_z_.size() != static_cast<Eigen::Index>(z.size()) ||
        !std::equal(z.begin(), z.end(), final_z_.data())) {
      return false;
    }
    nlp_.InnerMultipliers(final_mu_, final_costate_, final_gradient_, z, m);
    return true;
  }

 private:
  EvalStatus Derivatives(const double* z) {
    EvalStatus s = nlp_.FullG(z);
    if (s == EvalStatus::kOk) s = nlp_.FullJacobian(z);
    return s;
  }
  bool RaiseMu() {
    mu_ = std::max(mu_ * s_.mu_factor, s_.mu_min);
    return mu_ <= s_.mu_max;
  }
  al::InnerResult Stalled(al::InnerResult* r, const std::string& why) {
    r->stop = al::InnerStop::kStalled;
    r->message = why;
    mu_ = s_.mu_init;
    return *r;
  }

  // The forward pass of FDDP at step length alpha into trial_.
  EvalStatus Rollout(double alpha, const Eigen::VectorXd& z,
                     const Eigen::VectorXd& lo, const Eigen::VectorXd& hi) {
    trial_ = z;
    const std::vector<int>& y0 = model_.y_vars(0);
    const Eigen::VectorXd& dy0 = model_.initial_step();
    for (size_t c = 0; c < y0.size(); ++c) {
      const int j = y0[c];
      trial_[j] = std::clamp(z[j] + alpha * dy0[c], lo[j], hi[j]);
    }
    for (int k = 0; k + 1 < model_.num_stages(); ++k) {
      const std::vector<int>& y = model_.y_vars(k);
      dy_.resize(static_cast<int>(y.size()));
      for (size_t c = 0; c < y.size(); ++c) dy_[c] = trial_[y[c]] - z[y[c]];
      model_.ControlStep(k, alpha, dy_, &dv_);
      const std::vector<int>& v = model_.v_vars(k);
      for (size_t c = 0; c < v.size(); ++c) {
        const int j = v[c];
        trial_[j] = std::clamp(z[j] + dv_[c], lo[j], hi[j]);
      }
      const Eigen::VectorXd& gap = model_.gap(k);
      x_next_.resize(gap.size());
      const EvalStatus s =
          nlp_.inner().EvalDynamics(k, trial_.data(), x_next_.data());
      if (s != EvalStatus::kOk) return s;
      // (1 - alpha) of the gap f_k = F_k(z) - x_{k+1} is left open.
      const std::vector<int>& next = model_.y_vars(k + 1);
      for (Eigen::Index i = 0; i < gap.size(); ++i) {
        trial_[next[i]] = x_next_[i] - (1 - alpha) * gap[i];
      }
    }
    return EvalStatus::kOk;
  }

  WithoutDynamics& nlp_;
  solvers::DdpModel& model_;
  DdpSettings s_;
  std::vector<IterationRecord>* history_;
  double mu_;
  int steps_ = 0;
  int roundoff_steps_ = 0;  // Consecutive steps accepted within roundoff.
  Eigen::SparseMatrix<double> h_;
  Eigen::VectorXd grad_, trial_, dz_, dy_, dv_, lambda_, reduced_;
  std::vector<double> x_next_;
  Eigen::VectorXd final_z_, final_mu_, final_costate_, final_gradient_;
};

class Fddp final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "fddp";
    m.version = "1.0";
    m.backend_version = "Eigen " TRAJBENCH_EIGEN_VERSION " LLT";
    m.description =
        "feasibility-driven DDP (Crocoddyl's FDDP) with Box-DDP's control "
        "bounds, the inner solver of an augmented Lagrangian for the other "
        "constraints; needs explicit dynamics (multiple shooting)";
    m.capabilities = kNeedsExactHessian;
    // The outer loop's options; the line search is FDDP's own.
    for (OptionSpec& o : al::Options::Specs(200)) {
      if (o.name != "armijo_c1" && o.name != "backtracking_factor") {
        m.options.push_back(std::move(o));
      }
    }
    m.options.push_back(
        {"hessian",
         OptionType::kString,
         "exact",
         "exact: with every constraint's curvature, the dynamics' weighted "
         "by the costate (full DDP in the SQP view); gauss-newton: hess f + "
         "rho J^T J, the constraints' curvature dropped (iLQR, Crocoddyl's "
         "FDDP)",
         {"exact", "gauss-newton"}});
    auto positive = [](const char* name, const char* value, const char* what) {
      return OptionSpec{.name = name,
                        .type = OptionType::kDouble,
                        .default_value = value,
                        .description = what,
                        .minimum = 0,
                        .minimum_open = true};
    };
    m.options.push_back(positive("regularization_initial", "1e-9",
                                 "mu of the first backward pass"));
    m.options.push_back(positive("regularization_min", "1e-9",
                                 "mu is never lowered below this"));
    m.options.push_back(
        positive("regularization_max", "1e9",
                 "beyond this mu the subproblem stops (no step found)"));
    m.options.push_back({.name = "regularization_factor",
                         .type = OptionType::kDouble,
                         .default_value = "10",
                         .description = "mu is multiplied or divided by this",
                         .minimum = 1,
                         .minimum_open = true});
    m.options.push_back({.name = "accept_step",
                         .type = OptionType::kDouble,
                         .default_value = "0.1",
                         .description =
                             "th_acceptstep: the share of the expected "
                             "decrease a step must achieve",
                         .minimum = 0,
                         .maximum = 1,
                         .minimum_open = true,
                         .maximum_open = true});
    m.options.push_back(positive(
        "accept_negative_step", "2",
        "th_acceptnegstep: with gaps open and an expected increase, the "
        "largest accepted increase in multiples of it"));
    m.options.push_back({.name = "line_search_steps",
                         .type = OptionType::kInt,
                         .default_value = "10",
                         .description = "step lengths tried: 1, 1/2, ..., "
                                        "2^(1 - line_search_steps)",
                         .minimum = 1});
    return m;
  }

  explicit Fddp(const Options& options)
      : options_(options), al_(al::Options::From(options)) {
    s_.exact = options.GetString("hessian") == "exact";
    s_.mu_init = options.GetDouble("regularization_initial");
    s_.mu_min = options.GetDouble("regularization_min");
    s_.mu_max = options.GetDouble("regularization_max");
    s_.mu_factor = options.GetDouble("regularization_factor");
    s_.accept_step = options.GetDouble("accept_step");
    s_.accept_negative_step = options.GetDouble("accept_negative_step");
    s_.line_search_steps = options.GetInt("line_search_steps");
    if (!(s_.mu_min <= s_.mu_init && s_.mu_init <= s_.mu_max)) {
      throw OptionError(
          "regularization_min <= regularization_initial <= "
          "regularization_max must hold");
    }
  }

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override {
    for (const auto& [k, v] : options_.values()) {
      result->settings.emplace_back(k, v);
    }
    StageView view;
    if (!nlp.Stages(&view) || !view.has_dynamics()) {
      result->status = SolveStatus::kSkipped;
      result->native_message =
          "the NLP declares no explicit dynamics in its stage view (fddp "
          "needs rows x_{k+1} - F_k(x_k, u_k) = 0, as multiple shooting's "
          "continuity rows are; collocation's rows are implicit in the next "
          "state, and single shooting's NLP has no states)";
      return;
    }
    if (!nlp.has_hessian()) {
      result->status = SolveStatus::kSkipped;
      result->native_message =
          "fddp needs the NLP's Hessian of the Lagrangian, which this NLP "
          "does not provide";
      return;
    }
    WithoutDynamics phi_nlp(nlp, view);
    al::Subproblem probe(phi_nlp);
    const Eigen::SparseMatrix<double>& h = probe.hessian_pattern();
    std::vector<int> hr, hc;
    for (int c = 0; c < h.outerSize(); ++c) {
      for (int k = h.outerIndexPtr()[c]; k < h.outerIndexPtr()[c + 1]; ++k) {
        hr.push_back(h.innerIndexPtr()[k]);
        hc.push_back(c);
      }
    }
    std::unique_ptr<solvers::DdpModel> model;
    try {
      model = std::make_unique<solvers::DdpModel>(
          view, phi_nlp.full_dims(), phi_nlp.full_jac_rows().data(),
          phi_nlp.full_jac_cols().data(), static_cast<int>(hr.size()),
          hr.data(), hc.data());
    } catch (const std::invalid_argument& e) {
      result->status = SolveStatus::kSkipped;
      result->native_message =
          std::string("the NLP's structure does not fit DDP: ") + e.what();
      return;
    }
    DdpSettings s = s_;
    s.feasibility_tolerance = settings.feasibility_tolerance;
    DdpInner inner(phi_nlp, *model, s, &result->history);
    al::Solve(phi_nlp, settings, al_, inner, result);
    if (!inner.FinalMultipliers(result->z, &result->multipliers)) {
      result->multipliers = {};
    }
  }

 private:
  Options options_;
  al::Options al_;
  DdpSettings s_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::Fddp);
