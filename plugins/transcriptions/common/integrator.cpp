#include "integrator.h"

#include <cmath>
#include <stdexcept>

namespace trajbench::shooting {

Method ParseMethod(const std::string& name) {
  if (name == "euler-forward") return Method::kEulerForward;
  if (name == "rk4") return Method::kRk4;
  if (name == "euler-backward") return Method::kEulerBackward;
  if (name == "implicit-midpoint") return Method::kImplicitMidpoint;
  throw std::invalid_argument("unknown integrator '" + name + "'");
}

SegmentIntegrator::SegmentIntegrator(const Problem& problem, Method method,
                                     int substeps, double newton_tolerance,
                                     int newton_max_iterations)
    : problem_(problem),
      substeps_(substeps),
      newton_tol_(newton_tolerance),
      newton_max_(newton_max_iterations) {
  const ProblemInfo& info = problem.info();
  nx_ = info.nx();
  nu_ = info.nu();
  nz_ = nx_ + nu_ + 1;
  nq_ = nx_ + 2 * nu_ + 1;
  switch (method) {
    case Method::kEulerForward:
      a_ = Eigen::MatrixXd::Zero(1, 1);
      b_ = Eigen::VectorXd::Ones(1);
      c_ = Eigen::VectorXd::Zero(1);
      break;
    case Method::kRk4:
      a_ = Eigen::MatrixXd::Zero(4, 4);
      a_(1, 0) = 0.5;
      a_(2, 1) = 0.5;
      a_(3, 2) = 1.0;
      b_.resize(4);
      b_ << 1.0 / 6, 1.0 / 3, 1.0 / 3, 1.0 / 6;
      c_.resize(4);
      c_ << 0, 0.5, 0.5, 1;
      break;
    case Method::kEulerBackward:
      a_ = Eigen::MatrixXd::Ones(1, 1);
      b_ = Eigen::VectorXd::Ones(1);
      c_ = Eigen::VectorXd::Ones(1);
      break;
    case Method::kImplicitMidpoint:
      a_ = Eigen::MatrixXd::Constant(1, 1, 0.5);
      b_ = Eigen::VectorXd::Ones(1);
      c_ = Eigen::VectorXd::Constant(1, 0.5);
      break;
  }
  stages_ = static_cast<int>(b_.size());
  implicit_ = a_(0, 0) != 0.0;  // One-stage implicit methods only.
  f_.resize(nx_);
  l_grad_.resize(nz_);
  x_.resize(nx_);
  xi_.resize(nx_);
  ui_.resize(nu_);
  sum_k_.resize(nx_);
  jac_.resize(nx_, nz_);
  k_.assign(stages_, Eigen::VectorXd::Zero(nx_));
  dk_.assign(stages_, Eigen::MatrixXd::Zero(nx_, nq_));
  X_.resize(nx_, nq_);
  dxi_.resize(nx_, nq_);
  dui_.resize(nu_, nq_);
  rhs_.resize(nx_, nq_);
  newton_m_.resize(nx_, nx_);
  dti_.resize(nq_);
  dh_.resize(nq_);
  dl_.resize(nq_);
  lu_ = Eigen::PartialPivLU<Eigen::MatrixXd>(nx_);
}

EvalStatus SegmentIntegrator::F(double t, const Eigen::VectorXd& x,
                                const Eigen::VectorXd& u, bool jac,
                                std::string* error) {
  EvalStatus s = problem_.Dynamics(t, x.data(), u.data(), f_.data(),
                                   jac ? jac_.data() : nullptr);
  if (s != EvalStatus::kOk) *error = problem_.last_error();
  return s;
}

EvalStatus SegmentIntegrator::Integrate(double t0, double span, double tau_a,
                                        double tau_b, const double* xa,
                                        const double* ua, const double* ub,
                                        bool derivatives, SegmentOutput* out,
                                        std::string* error) {
  const int M = substeps_;
  const double dtau = (tau_b - tau_a) / M;
  const double h = dtau * span;
  const Eigen::Map<const Eigen::VectorXd> Ua(ua, nu_), Ub(ub, nu_);
  x_ = Eigen::Map<const Eigen::VectorXd>(xa, nx_);
  out->cost = 0;
  out->times.clear();
  out->states.clear();
  const int iS = nx_ + 2 * nu_;  // Column of S in q.
  if (derivatives) {
    X_.setZero();
    X_.leftCols(nx_).setIdentity();
    out->dcost.setZero(nq_);
    dh_.setZero();
    dh_(iS) = dtau;
  }
  for (int j = 0; j < M; ++j) {
    const double tj = t0 + (tau_a + j * dtau) * span;
    out->times.push_back(tj);
    out->states.push_back(x_);
    double step_cost = 0;
    for (int i = 0; i < stages_; ++i) {
      const double ti = tj + c_(i) * h;
      const double theta = (j + c_(i)) / M;
      ui_ = (1 - theta) * Ua + theta * Ub;
      xi_ = x_;
      for (int l = 0; l < i; ++l) xi_ += h * a_(i, l) * k_[l];
      if (implicit_) {
        // Newton on r(k) = k - f(t_i, x + h a k, u_i), from k = f(t_i, x, u_i).
        const double a = a_(i, i);
        EvalStatus s = F(ti, xi_, ui_, false, error);
        if (s != EvalStatus::kOk) return s;
        k_[i] = f_;
        bool converged = false;
        for (int it = 0; it < newton_max_; ++it) {
          Eigen::VectorXd& y = sum_k_;
          y = xi_ + h * a * k_[i];
          s = F(ti, y, ui_, true, error);
          if (s != EvalStatus::kOk) return s;
          const double res = (k_[i] - f_).lpNorm<Eigen::Infinity>();
          if (res <= newton_tol_ * (1 + k_[i].lpNorm<Eigen::Infinity>())) {
            converged = true;
            break;
          }
          newton_m_ = -h * a * jac_.leftCols(nx_);
          newton_m_.diagonal().array() += 1.0;
          lu_.compute(newton_m_);
          k_[i] -= lu_.solve(k_[i] - f_);
          if (!k_[i].allFinite()) break;
        }
        if (!converged) {
          *error =
              "Newton's method of the implicit step did not converge at t = " +
              std::to_string(ti);
          return EvalStatus::kEvalError;
        }
        xi_ += h * a * k_[i];
      }
      // f, its Jacobian and L at the stage.
      EvalStatus s = F(ti, xi_, ui_, derivatives, error);
      if (s != EvalStatus::kOk) return s;
      if (!implicit_) k_[i] = f_;
      double l = 0;
      s = problem_.RunningCost(ti, xi_.data(), ui_.data(), &l,
                               derivatives ? l_grad_.data() : nullptr);
      if (s != EvalStatus::kOk) {
        *error = problem_.last_error();
        return s;
      }
      step_cost += b_(i) * l;
      if (!derivatives) continue;
      // Stage input sensitivities.
      dti_.setZero();
      dti_(iS) = tau_a + (j + c_(i)) * dtau;
      dui_.setZero();
      dui_.middleCols(nx_, nu_).diagonal().setConstant(1 - theta);
      dui_.middleCols(nx_ + nu_, nu_).diagonal().setConstant(theta);
      dxi_ = X_;
      sum_k_.setZero();
      for (int l = 0; l < i; ++l) {
        dxi_ += h * a_(i, l) * dk_[l];
        sum_k_ += a_(i, l) * k_[l];
      }
      dxi_ += sum_k_ * dh_;
      // rhs = J_x dx_i + J_u du_i + J_t dt_i (without the implicit k_i term).
      rhs_.noalias() = jac_.leftCols(nx_) * dxi_;
      rhs_.noalias() += jac_.middleCols(nx_, nu_) * dui_;
      rhs_ += jac_.col(nx_ + nu_) * dti_;
      if (implicit_) {
        const double a = a_(i, i);
        rhs_ += a * (jac_.leftCols(nx_) * k_[i]) * dh_;
        newton_m_ = -h * a * jac_.leftCols(nx_);
        newton_m_.diagonal().array() += 1.0;
        lu_.compute(newton_m_);
        dk_[i] = lu_.solve(rhs_);
        dxi_ += h * a * dk_[i] + a * k_[i] * dh_;
      } else {
        dk_[i] = rhs_;
      }
      // d(h b_i L_i)/dq.
      Eigen::Map<const Eigen::RowVectorXd> gl(l_grad_.data(), nz_);
      dl_.noalias() = gl.head(nx_) * dxi_;
      dl_.noalias() += gl.segment(nx_, nu_) * dui_;
      dl_ += gl(nx_ + nu_) * dti_;
      out->dcost += h * b_(i) * dl_ + b_(i) * l * dh_;
    }
    out->cost += h * step_cost;
    // x_{j+1} = x_j + h sum b_i k_i.
    sum_k_.setZero();
    for (int i = 0; i < stages_; ++i) sum_k_ += b_(i) * k_[i];
    x_ += h * sum_k_;
    if (derivatives) {
      for (int i = 0; i < stages_; ++i) X_ += h * b_(i) * dk_[i];
      X_ += sum_k_ * dh_;
    }
    if (!x_.allFinite()) {
      *error = "the integration diverged (non-finite state) at t = " +
               std::to_string(tj + h);
      return EvalStatus::kEvalError;
    }
  }
  out->times.push_back(t0 + tau_b * span);
  out->states.push_back(x_);
  out->x = x_;
  if (derivatives) out->dx = X_;
  return EvalStatus::kOk;
}

}  // namespace trajbench::shooting
