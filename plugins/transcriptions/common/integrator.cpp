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
  newton_step_.resize(nx_);
  newton_rhs_.resize(nx_);
  StageRecord r;
  r.y.resize(nx_);
  r.u.resize(nu_);
  r.lgrad.resize(nz_);
  r.jac.resize(nx_, nz_);
  r.z.resize(nz_, nq_);
  r.dk.resize(nx_, nq_);
  r.dl.resize(nq_);
  records_.assign(static_cast<size_t>(substeps_) * stages_, r);
  kbar_.assign(stages_, Eigen::VectorXd::Zero(nx_));
  xbar_.resize(nx_);
  xbar_next_.resize(nx_);
  stage_bar_.resize(nx_);
  adj_rhs_.resize(nx_);
  point_hess_.resize(nz_ * nz_);
  pz_.resize(nz_, nq_);
  c_row_.resize(nq_);
}

void SegmentIntegrator::Prepare(SegmentOutput* out) const {
  out->x = Eigen::VectorXd::Zero(nx_);
  out->dx = Eigen::MatrixXd::Zero(nx_, nq_);
  out->dcost = Eigen::RowVectorXd::Zero(nq_);
  out->times.assign(substeps_ + 1, 0.0);
  out->states.assign(substeps_ + 1, Eigen::VectorXd::Zero(nx_));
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
  return Run(t0, span, tau_a, tau_b, xa, ua, ub, derivatives, false, out,
             error);
}

EvalStatus SegmentIntegrator::Run(double t0, double span, double tau_a,
                                  double tau_b, const double* xa,
                                  const double* ua, const double* ub,
                                  bool derivatives, bool record,
                                  SegmentOutput* out, std::string* error) {
  const int M = substeps_;
  const double dtau = (tau_b - tau_a) / M;
  const double h = dtau * span;
  const Eigen::Map<const Eigen::VectorXd> Ua(ua, nu_), Ub(ub, nu_);
  x_ = Eigen::Map<const Eigen::VectorXd>(xa, nx_);
  out->cost = 0;
  // Sized on the first call, then only overwritten: no allocation per
  // evaluation (an Eigen vector copied into a vector would allocate).
  if (out->times.size() != static_cast<size_t>(M) + 1) {
    out->times.assign(M + 1, 0.0);
    out->states.assign(M + 1, Eigen::VectorXd::Zero(nx_));
  }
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
    out->times[j] = tj;
    out->states[j] = x_;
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
          // Into preallocated vectors: no temporaries per iteration.
          newton_rhs_ = k_[i] - f_;
          newton_step_ = lu_.solve(newton_rhs_);
          k_[i] -= newton_step_;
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
      // Products with .noalias(): without it Eigen evaluates each into a
      // heap temporary.
      dxi_.noalias() += sum_k_ * dh_;
      // rhs = J_x dx_i + J_u du_i + J_t dt_i (without the implicit k_i term).
      rhs_.noalias() = jac_.leftCols(nx_) * dxi_;
      rhs_.noalias() += jac_.middleCols(nx_, nu_) * dui_;
      rhs_.noalias() += jac_.col(nx_ + nu_) * dti_;
      if (implicit_) {
        const double a = a_(i, i);
        newton_rhs_.noalias() = jac_.leftCols(nx_) * k_[i];
        newton_rhs_ *= a;
        rhs_.noalias() += newton_rhs_ * dh_;
        newton_m_ = -h * a * jac_.leftCols(nx_);
        newton_m_.diagonal().array() += 1.0;
        lu_.compute(newton_m_);
        dk_[i] = lu_.solve(rhs_);
        dxi_ += h * a * dk_[i];
        newton_rhs_ = a * k_[i];
        dxi_.noalias() += newton_rhs_ * dh_;
      } else {
        dk_[i] = rhs_;
      }
      // d(h b_i L_i)/dq.
      Eigen::Map<const Eigen::RowVectorXd> gl(l_grad_.data(), nz_);
      dl_.noalias() = gl.head(nx_) * dxi_;
      dl_.noalias() += gl.segment(nx_, nu_) * dui_;
      dl_ += gl(nx_ + nu_) * dti_;
      out->dcost += h * b_(i) * dl_ + b_(i) * l * dh_;
      if (record) {
        StageRecord& r = records_[static_cast<size_t>(j) * stages_ + i];
        r.t = ti;
        r.y = xi_;
        r.u = ui_;
        r.lgrad = l_grad_;
        r.jac = jac_;
        r.z.topRows(nx_) = dxi_;
        r.z.middleRows(nx_, nu_) = dui_;
        r.z.row(nx_ + nu_) = dti_;
        r.dk = dk_[i];
        r.dl = dl_;
      }
    }
    out->cost += h * step_cost;
    // x_{j+1} = x_j + h sum b_i k_i.
    sum_k_.setZero();
    for (int i = 0; i < stages_; ++i) sum_k_ += b_(i) * k_[i];
    x_ += h * sum_k_;
    if (derivatives) {
      for (int i = 0; i < stages_; ++i) X_ += h * b_(i) * dk_[i];
      X_.noalias() += sum_k_ * dh_;
    }
    if (!x_.allFinite()) {
      *error = "the integration diverged (non-finite state) at t = " +
               std::to_string(tj + h);
      return EvalStatus::kEvalError;
    }
  }
  out->times[M] = t0 + tau_b * span;
  out->states[M] = x_;
  out->x = x_;
  if (derivatives) out->dx = X_;
  return EvalStatus::kOk;
}

// The Hessian of  y = omega^T x(t_b) + w cost  with respect to q: a
// second-order adjoint (forward-over-reverse; Griewank and Walther,
// "Evaluating Derivatives", 2nd ed., sections 5.4 and 5.5; the same
// construction as the second-order sensitivities of Hairer, Norsett and
// Wanner vol. I, II.6, but in reverse).
//
// The segment is a straight-line program of elementals v_e = phi_e(args_e).
// Write it as F(v, q) = 0 with F_e = v_e - phi_e; then, with Z_e = d args_e /
// dq the forward sensitivities of the arguments and vbar the adjoint
// (F_v^T vbar = dy/dv: vbar_e is the total derivative of y with respect to
// v_e), differentiating F(v(q), q) = 0 twice gives
//
//   d^2 y / dq^2 = sum_e Z_e^T (vbar_e^T nabla^2 phi_e) Z_e.          (*)
//
// (*) holds for implicit equations too, since only F_v's invertibility is
// used (the implicit function theorem). The elementals of one substep of
// length h = dtau S (S in q, so dh/dq = dtau e_S, constant) are:
//   stage i:  y_i = x_j + h sum_{l<i} a_il k_l     (explicit; x_j + h a k_i
//             for the one-stage implicit methods, an implicit equation),
//             k_i = f(t_i, y_i, u_i),  L_i = L(t_i, y_i, u_i),
//             with t_i and u_i linear in q (no second derivatives);
//   step:     x_{j+1} = x_j + h sum_i b_i k_i,  cost += h sum_i b_i L_i.
// The nonlinear ones are f and L at the stage points, whose weighted
// Hessian is the problem's PointHessian(mu = kbar_i, w = Lbar_i), and the
// products of h with a vector p, whose Hessian in (h, p) is
// [[0, pbar^T], [pbar, 0]] and so contributes dh^T (pbar^T dp) + (.)^T. All
// of the latter share dh, so they are summed into one row c and added once:
//
//   H = sum_{j,i} Z_i^T P_i Z_i + dh^T c + c^T dh,
//   c = sum_j [ xbar_{j+1}^T sum_i b_i dk_i + w sum_i b_i dL_i
//               + sum_i ybar_i^T sum_{l<i} a_il dk_l ]     (a_ii for implicit)
//
// The reverse sweep, substeps j = M-1 .. 0 from xbar_M = omega:
//   kbar_i = h b_i xbar_{j+1},  Lbar_i = w h b_i,  xbar_j = xbar_{j+1};
//   stages i = s-1 .. 0:
//     explicit:  ybar_i = J_y,i^T kbar_i + Lbar_i grad_y L_i;
//                kbar_l += h a_il ybar_i (l < i);  xbar_j += ybar_i;
//     implicit:  k_i appears in y_i = x_j + h a k_i, so kbar_i gains
//                h a ybar_i and ybar_i = J_y^T kbar_i + Lbar_i grad_y L_i:
//                (I - h a J_y)^T ybar_i = J_y^T kbar_i + Lbar_i grad_y L_i
//                (the transposed Newton matrix), then kbar_i += h a ybar_i,
//                xbar_j += ybar_i;
//   and P_i = PointHessian at (t_i, y_i, u_i) with the final kbar_i, Lbar_i.
// The forward pass (Run with record) stores Z_i = d(y_i, u_i, t_i)/dq, dk_i
// and dL_i, the same sensitivities as the Jacobian.
EvalStatus SegmentIntegrator::Hessian(double t0, double span, double tau_a,
                                      double tau_b, const double* xa,
                                      const double* ua, const double* ub,
                                      const double* weight, double cost_weight,
                                      SegmentOutput* out, Eigen::MatrixXd* hess,
                                      std::string* error) {
  EvalStatus s =
      Run(t0, span, tau_a, tau_b, xa, ua, ub, true, true, out, error);
  if (s != EvalStatus::kOk) return s;
  const int M = substeps_;
  const double dtau = (tau_b - tau_a) / M;
  const double h = dtau * span;
  const int iS = nx_ + 2 * nu_;
  hess->setZero(nq_, nq_);
  c_row_.setZero();
  xbar_next_ = Eigen::Map<const Eigen::VectorXd>(weight, nx_);
  Eigen::Map<const Eigen::MatrixXd> P(point_hess_.data(), nz_, nz_);
  for (int j = M - 1; j >= 0; --j) {
    const StageRecord* rec = &records_[static_cast<size_t>(j) * stages_];
    xbar_ = xbar_next_;
    for (int i = 0; i < stages_; ++i) {
      kbar_[i] = h * b_(i) * xbar_next_;
      c_row_.noalias() += b_(i) * (xbar_next_.transpose() * rec[i].dk);
      c_row_ += cost_weight * b_(i) * rec[i].dl;
    }
    for (int i = stages_ - 1; i >= 0; --i) {
      const StageRecord& r = rec[i];
      const double lbar = cost_weight * h * b_(i);
      const auto jy = r.jac.leftCols(nx_);
      adj_rhs_.noalias() = jy.transpose() * kbar_[i];
      adj_rhs_ += lbar * r.lgrad.head(nx_);
      if (implicit_) {
        const double a = a_(i, i);
        // Factor M^T itself: Eigen's transposed LU solve permutes in place,
        // which allocates.
        newton_m_ = -h * a * jy.transpose();
        newton_m_.diagonal().array() += 1.0;
        lu_.compute(newton_m_);
        stage_bar_ = lu_.solve(adj_rhs_);
        kbar_[i] += h * a * stage_bar_;
        c_row_.noalias() += a * (stage_bar_.transpose() * r.dk);
      } else {
        stage_bar_ = adj_rhs_;
        for (int l = 0; l < i; ++l) {
          if (a_(i, l) == 0.0) continue;
          kbar_[l] += h * a_(i, l) * stage_bar_;
          c_row_.noalias() += a_(i, l) * (stage_bar_.transpose() * rec[l].dk);
        }
      }
      xbar_ += stage_bar_;
      s = problem_.PointHessian(r.t, r.y.data(), r.u.data(), kbar_[i].data(),
                                lbar, nullptr, point_hess_.data());
      if (s != EvalStatus::kOk) {
        *error = problem_.last_error();
        return s;
      }
      pz_.noalias() = P * r.z;
      hess->noalias() += r.z.transpose() * pz_;
    }
    xbar_next_ = xbar_;
  }
  // dh = dtau e_S: the bilinear terms fill row and column S.
  hess->row(iS) += dtau * c_row_;
  hess->col(iS) += dtau * c_row_.transpose();
  return EvalStatus::kOk;
}

}  // namespace trajbench::shooting
