// The quadratic model of a staged NLP with explicit dynamics (StageView,
// trajbench/nlp.h) in the form differential dynamic programming works on,
// and its backward (Riccati) pass with control bounds.
//
// States and controls. Stage k's variables w_k begin (k >= 1) with its
// state x_k (num_states entries); the rest of them, r_k, are not defined by
// the dynamics. With p the global variables, the DDP's state is
// y_k = (w_k, p) and its control v_k = r_{k+1}, so that
//
//   y_{k+1} = (F_k(y_k, v_k), v_k, p),   k = 0 .. S-2,
//
// F_k the NLP's dynamics (its rows x_{k+1} - F_k = 0); multiple shooting's
// controls, linear between the knots, make F_k depend on u_{k+1}, which
// this form allows. y_0 has no dynamics: it is optimized over its bounds
// at the start of the rollout.
//
// The objective phi(z) (the augmented Lagrangian of the NLP's other rows)
// enters through its gradient and the lower triangle of its Hessian, each
// entry assigned to one stage cost: an entry within stage k's variables,
// or with a global one, to l_k(y_k); one between stage k's variables and
// stage k+1's r_{k+1} to l_k(y_k, v_k); the globals alone to l_0. An entry
// coupling stage k's variables with stage k+1's state has no place (l_k
// does not see x_{k+1} beside y_k): the constructor rejects it.
//
// The gaps f_k = F_k(z) - x_{k+1} are kept, not assumed zero: the backward
// pass propagates V'_y + V'_yy f_k (the feasibility-driven DDP of Mastalli
// et al., "Crocoddyl", ICRA 2020, section IV), so that the step of the
// linear model closes them. Control bounds by the projected Newton box QP
// of Tassa, Mansard and Todorov ("Control-limited differential dynamic
// programming", ICRA 2014, algorithm 1): the feedback K is zero on the
// clamped controls.
//
// Dense blocks per stage, allocated at construction; a pass still makes
// small temporaries (the box QPs' free-set factors, per-stage products).
// Not thread-safe.
#ifndef TRAJBENCH_PLUGINS_SOLVERS_DDP_DDP_MODEL_H_
#define TRAJBENCH_PLUGINS_SOLVERS_DDP_DDP_MODEL_H_

#include <Eigen/Dense>
#include <vector>

#include "trajbench/nlp.h"

namespace trajbench::solvers {

class DdpModel {
 public:
  // The structure: the view (with explicit dynamics), the Jacobian's
  // structure of all m rows, and the lower triangle of phi's Hessian
  // (hess_nnz entries, row >= col). Throws std::invalid_argument, naming
  // the entry, for a Hessian entry without a place (above) or a dynamics
  // row touching variables other than stage k's, stage k+1's and the
  // globals.
  DdpModel(const StageView& view, const NlpDims& dims, const int* jac_rows,
           const int* jac_cols, int hess_nnz, const int* hess_rows,
           const int* hess_cols);

  int num_stages() const { return static_cast<int>(y_.size()); }
  // The variables (NLP indices) of y_k, k < S, and of v_k, k < S - 1.
  const std::vector<int>& y_vars(int k) const { return y_[k]; }
  const std::vector<int>& v_vars(int k) const { return v_[k]; }

  // The model at a point: phi's gradient (n) and Hessian values (in the
  // constructor's order), the Jacobian values of all rows and g (m).
  void Load(const double* grad, const double* hess_values,
            const double* jac_values, const double* g);

  // The backward pass of the loaded model at z, mu added to the diagonal of
  // every Q_vv and of y_0's value-function Hessian, the controls and y_0
  // boxed by lo - z <= dz <= hi - z (n entries each; the states' entries
  // are not read). False if one of those is not positive definite on its
  // free variables (raise mu).
  bool Backward(double mu, const double* z, const double* lo, const double* hi);

  // After Backward: y_0's step, and the control step of stage k for a
  // deviation dy of y_k: alpha k_k + K_k dy.
  const Eigen::VectorXd& initial_step() const { return dy0_; }
  void ControlStep(int k, double alpha, const Eigen::VectorXd& dy,
                   Eigen::VectorXd* dv) const;
  // The step of the linear model (n entries): y_0's step, then
  // dv_k = k_k + K_k dy_k (not clamped: where K_k dy_k leaves the box the
  // forward pass's step differs from it) and
  // dy_{k+1} = A_k dy_k + B_k dv_k + (f_k, 0, 0).
  void LinearStep(Eigen::VectorXd* dz) const;
  // dz^T H dz with the loaded Hessian.
  double Curvature(const Eigen::VectorXd& dz) const;
  // The gap f_k = F_k(z) - x_{k+1} of the loaded model (num_states).
  const Eigen::VectorXd& gap(int k) const { return gap_[k]; }
  // max_k ||f_k||_inf of the loaded model.
  double MaxGap() const;
  // The dynamics rows' multipliers lambda (m entries, zero elsewhere) that
  // make the Lagrangian's gradient grad phi + J_dyn^T lambda zero on every
  // state x_k, k >= 1 (the adjoint equations, backwards from the last
  // stage), and that gradient (n entries): on the other variables, the
  // gradient of phi along the dynamics' solutions.
  void Costate(Eigen::VectorXd* lambda, Eigen::VectorXd* reduced) const;

 private:
  // Where a Hessian entry goes: stage, block (0: l_yy, 1: l_vy), indices.
  struct HessSlot {
    int stage, block, a, b;
  };
  // Where a dynamics row's Jacobian entry goes: step k, row i of A_k or
  // B_k (block 0 or 1), column c; block -1 for the identity on x_{k+1}.
  struct JacSlot {
    int step, block, i, c;
  };

  int n_ = 0, m_ = 0, nx_ = 0;
  std::vector<int> dynamics_row_;  // Per step k: its first row.
  std::vector<std::vector<int>> y_, v_;
  std::vector<int> grad_stage_, grad_pos_;  // Per variable: l_y's place.
  std::vector<HessSlot> hess_slot_;
  std::vector<JacSlot> jac_slot_;  // Per Jacobian entry.
  // The loaded model.
  Eigen::VectorXd grad_;
  std::vector<double> hess_values_;
  std::vector<int> hess_rows_, hess_cols_;
  std::vector<Eigen::VectorXd> l_y_, gap_;
  std::vector<Eigen::MatrixXd> l_yy_, l_vy_, a_, b_;
  // The backward pass: per step, k_k and K_k; y_0's step.
  std::vector<Eigen::VectorXd> k_;
  std::vector<Eigen::MatrixXd> big_k_;
  Eigen::VectorXd dy0_;
  // Workspace per step (sizes differ between stages).
  std::vector<Eigen::VectorXd> v_x_, q_v_, q_y_, lo_v_, hi_v_;
  std::vector<Eigen::MatrixXd> v_xx_, q_vv_, q_vy_, q_yy_, va_, vb_;
};

// min q^T x + 1/2 x^T H x  s.t.  lo <= x <= hi, H symmetric, by the
// projected Newton method of Tassa, Mansard and Todorov (2014, algorithm 1)
// from x (clamped into the box first). On return *x is the minimizer,
// free[i] says whether x_i is not clamped (off its bounds, or at one with
// a gradient that does not push against it), and *llt holds the Cholesky factor
// of H restricted to the free variables (in their order). False if that
// restriction is not positive definite.
bool BoxQp(const Eigen::MatrixXd& h, const Eigen::VectorXd& q,
           const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
           Eigen::VectorXd* x, std::vector<char>* free,
           Eigen::LLT<Eigen::MatrixXd>* llt);

}  // namespace trajbench::solvers

#endif  // TRAJBENCH_PLUGINS_SOLVERS_DDP_DDP_MODEL_H_
