// The augmented Lagrangian machinery shared by this project's own solvers
// (gradient-descent, newton): one outer loop, one subproblem, two inner
// minimizers.
//
// The NLP  min f(z)  s.t.  z_l <= z <= z_u,  g_l <= g(z) <= g_u  is solved
// by the method of multipliers in its bound-constrained form (Nocedal and
// Wright, Numerical Optimization, 2nd ed., section 17.4, the LANCELOT
// formulation of Conn, Gould and Toint 1992): the bounds stay explicit and
// every iterate satisfies them (the inner minimizers project onto the box),
// while every general constraint, equality or inequality, enters the
// subproblem
//
//   phi(z) = f(z) + sum_i psi_i(g_i(z)),
//   psi_i(g) = rho/2 d_i^2 - lambda_i^2 / (2 rho),
//   d_i = g + lambda_i / rho - P_i(g + lambda_i / rho),
//
// with P_i the projection onto [g_l_i, g_u_i]. This is the slack form of
// N&W (17.50) with the slack minimized out in closed form (the PHR
// augmented Lagrangian of Rockafellar 1973, as in ALGENCAN: Birgin and
// Martinez, Practical Augmented Lagrangian Methods, 2014, chapter 4). For an
// equality (g_l = g_u = c) it is N&W (17.36): lambda (g - c) + rho/2 (g-c)^2.
// Multipliers follow the NLP contract's sign (L = f + lambda^T g): positive
// at an active upper side, negative at an active lower side.
//
//   grad phi = grad f + J^T mu,       mu = rho d (the first-order update of
//                                     the multipliers, N&W (17.39)),
//   hess phi = hess f + sum_i mu_i hess g_i + rho J_A^T J_A   (exact except
//   where g_i + lambda_i/rho sits exactly on a bound), with A the rows where
//   P_i is at a bound (every equality, and every inequality pushed past its
//   side).
//
// The measures (all in the NLP's units):
//   violation      max_i dist(g_i, [g_l_i, g_u_i]) (bounds hold exactly),
//   residual       ||r||_inf, r = g - P(g + lambda/rho): the slack form's
//                  constraint violation; it bounds the violation and also
//                  measures complementarity (r = 0 iff g is feasible and
//                  lambda is consistent with which side is active),
//   dual           ||P_box(z - grad_z L(z, mu)) - z||_inf / s_d, the
//                  projected gradient of the Lagrangian, scaled as Ipopt
//                  scales its dual infeasibility (Waechter and Biegler 2006,
//                  eq. (5)): s_d = max(100, ||mu||_1 / m) / 100.
// Solved: residual <= SolveSettings::feasibility_tolerance and dual <=
// SolveSettings::optimality_tolerance.
#ifndef TRAJBENCH_PLUGINS_SOLVERS_COMMON_AUGMENTED_LAGRANGIAN_H_
#define TRAJBENCH_PLUGINS_SOLVERS_COMMON_AUGMENTED_LAGRANGIAN_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <chrono>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "trajbench/nlp.h"
#include "trajbench/options.h"
#include "trajbench/solver.h"

namespace trajbench::al {

// The bound-constrained subproblem min phi(z) s.t. z_l <= z <= z_u for the
// current (lambda, rho). Every buffer is allocated at construction; an
// evaluation allocates nothing.
class Subproblem {
 public:
  explicit Subproblem(Nlp& nlp);

  int n() const { return dims_.n; }
  int m() const { return dims_.m; }
  const Eigen::VectorXd& lower() const { return z_l_; }
  const Eigen::VectorXd& upper() const { return z_u_; }
  bool has_bounds() const { return has_bounds_; }
  bool has_hessian() const { return nlp_.has_hessian(); }
  Nlp& nlp() { return nlp_; }

  void SetMultipliers(const Eigen::VectorXd& lambda, double rho);
  const Eigen::VectorXd& lambda() const { return lambda_; }
  double rho() const { return rho_; }

  // phi(z). kEvalError (also for a non-finite value) or kFatal with error().
  EvalStatus Value(const double* z, double* phi);
  // phi(z) and grad phi(z); afterwards g(), mu(), jacobian values and the
  // active set describe z.
  EvalStatus Gradient(const double* z, double* phi, double* grad);

  // The Hessian of phi at the z of the last Gradient() call, as the lower
  // triangle of a matrix with a fixed pattern (hessian_pattern(), built once
  // at construction: the NLP's Hessian structure, the pairs of every
  // Jacobian row, and the diagonal). With constraint_curvature false, the
  // sum_i mu_i hess g_i terms are dropped (Gauss-Newton on the augmented
  // Lagrangian's sum of squares; hess f is kept).
  EvalStatus Hessian(const double* z, bool constraint_curvature,
                     Eigen::SparseMatrix<double>* h);
  // A lower-triangular matrix with the fixed pattern, values zero.
  const Eigen::SparseMatrix<double>& hessian_pattern() const {
    return pattern_;
  }

  // Measures at the z of the last Gradient() call.
  double Violation() const;
  double Residual() const;
  // ||P(z - J^T v) - z||_inf / ||v||_inf, v = g - P(g) the violation: the
  // projected gradient of 1/2 ||v||^2 relative to the violation. Zero where
  // z, infeasible, is a stationary point of the infeasibility on the box,
  // where no penalty can move the method (NaN where z is feasible).
  double InfeasibilityStationarity(const Eigen::VectorXd& z);
  const Eigen::VectorXd& mu() const { return mu_; }
  double objective() const { return f_; }

  const std::string& error() const { return error_; }
  // A gradient-sized buffer for the line search.
  Eigen::VectorXd& scratch() { return scratch_; }

 private:
  EvalStatus Check(EvalStatus s, const char* what);
  void UpdateShift();

  Nlp& nlp_;
  NlpDims dims_;
  Eigen::VectorXd z_l_, z_u_, g_l_, g_u_;
  bool has_bounds_ = false;
  std::vector<int> jac_rows_, jac_cols_, hess_rows_, hess_cols_;
  Eigen::VectorXd jac_values_, hess_values_;
  Eigen::VectorXd g_, grad_f_, lambda_, mu_, zero_m_, scratch_, violation_,
      infeasibility_gradient_;
  std::vector<char> active_;
  double rho_ = 1.0;
  double f_ = 0.0;
  // Fixed Hessian pattern and where each contribution goes in its values.
  Eigen::SparseMatrix<double> pattern_;
  std::vector<int> hess_slot_;  // Per NLP Hessian entry.
  // Per Jacobian row i: the entries k of row i (into jac_values_), and per
  // pair (a, b) of them with col(a) >= col(b), the value slot.
  std::vector<int> row_start_, row_entries_;
  std::vector<int> pair_start_, pair_a_, pair_b_, pair_slot_;
  std::string error_;
};

// Why an inner minimization stopped.
enum class InnerStop {
  kConverged,       // Projected gradient <= omega.
  kIterationLimit,  // Its iteration budget.
  kStalled,         // The line search found no decrease (roundoff).
  kEvalError,       // The line search could not get past evaluation errors.
  kFatal,           // An evaluation failed fatally.
  kTimeLimit,
};

struct InnerResult {
  InnerStop stop = InnerStop::kConverged;
  int iterations = 0;  // Accepted steps.
  std::string message;
};

// A wall-clock deadline (SolveSettings::max_wall_time), or none.
class Deadline {
 public:
  explicit Deadline(double seconds);
  bool Passed() const;

 private:
  bool active_;
  std::chrono::steady_clock::time_point end_;
};

// The inner minimizers' stopping test, in this order: converged (as the
// minimizer judges it), r->iterations at max_iterations, the deadline
// passed. Sets r->stop and returns true if one of them holds.
bool InnerStops(bool converged, int max_iterations, const Deadline& deadline,
                InnerResult* r);

// A minimizer of the bound-constrained subproblem.
class InnerSolver {
 public:
  virtual ~InnerSolver() = default;
  // Minimizes phi from *z (feasible for the box) until the projected
  // gradient ||P(z - grad phi) - z||_inf <= omega or max_iterations steps.
  virtual InnerResult Minimize(Subproblem& phi, Eigen::VectorXd* z,
                               double omega, int max_iterations,
                               const Deadline& deadline) = 0;
  // Constraints the inner solver keeps itself, outside phi (a DDP's
  // dynamics): at the z of sp's last Gradient(), adds their J^T lambda
  // (lambda the inner solver's multiplier estimate) to *grad, the gradient
  // of phi there, and returns their largest violation. The outer loop's
  // measures then cover them: the dual measure is taken on the gradient so
  // augmented, and the violation and residual are at least the returned
  // value. Called after every subproblem, the last time at the returned
  // point. None by default.
  virtual double AddKeptConstraints(const Subproblem& sp,
                                    const Eigen::VectorXd& z,
                                    Eigen::VectorXd* grad) {
    (void)sp, (void)z, (void)grad;
    return 0.0;
  }
};

// The outer loop's and the line search's options, shared by both plugins
// (the default of max_inner_iterations differs).
struct Options {
  int max_inner_iterations = 1000;
  double initial_penalty = 10.0;
  double penalty_growth = 10.0;
  double max_penalty = 1e10;
  double acceptable_tolerance = 1e-6;
  int max_restarts = 5;

  static std::vector<OptionSpec> Specs(int default_max_inner_iterations);
  static Options From(const trajbench::Options& options);
};

// Projection onto [lo, hi] componentwise.
void Project(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
             Eigen::VectorXd* z);
// ||P(z - grad) - z||_inf.
double ProjectedGradientNorm(const Eigen::VectorXd& z,
                             const Eigen::VectorXd& grad,
                             const Eigen::VectorXd& lo,
                             const Eigen::VectorXd& hi);

// Backtracking (Armijo) search along the projection arc
// z(alpha) = P(z + alpha p) (Bertsekas, Nonlinear Programming, 2nd ed.,
// section 2.3.2): accepts the first alpha = alpha0 beta^k with
//   phi(z(alpha)) <= phi(z) + c1 grad^T (z(alpha) - z)
// (N&W (3.4) along the arc). A trial point where phi cannot be evaluated is
// rejected like one without enough decrease: the step is cut, as Ipopt cuts
// it. Near a minimizer the decrease c1 grad^T step falls below the roundoff
// of phi itself and the test can never pass; so a trial whose phi is within
// roundoff of phi(z) (|phi_t - phi| <= 1e3 eps max(1, |phi|)) is judged by
// its slope instead, with the approximate Wolfe conditions of Hager and
// Zhang (SIAM J. Optim. 16, 2005, section 4): sigma g^T s <= g_t^T s <=
// (2 delta - 1) g^T s, s = z(alpha) - z, delta = 0.1, sigma = 0.9.
// phi_ref, if given, replaces phi(z) on the right of the Armijo test (the
// nonmonotone rule of Grippo, Lampariello and Lucidi 1986: the largest phi
// of the last few iterates). On success *z, *phi hold the new point.
struct LineSearchResult {
  InnerStop stop = InnerStop::kConverged;  // kConverged = a step was taken.
  double alpha = 0.0;
  int eval_errors = 0;
};
LineSearchResult ProjectedArmijo(Subproblem& phi_fn, const Eigen::VectorXd& p,
                                 const Eigen::VectorXd& grad, double alpha0,
                                 double c1, double beta, Eigen::VectorXd* z,
                                 double* phi, Eigen::VectorXd* trial,
                                 double phi_ref = NAN);

// Runs the method of multipliers with `inner` from nlp.InitialPoint()
// (projected onto the bounds). A subproblem that ends at an infeasible
// stationary point of the infeasibility (InfeasibilityStationarity() at
// most the optimality tolerance) restarts the method from the initial
// point, multipliers zero, with the penalty raised by penalty_growth, at
// most max_restarts times; then the NLP is declared infeasible. Fills
// *result: status, native code and
// message (with the final measures), point, iterations (inner steps in
// total, bounded by SolveSettings::max_iterations), one history record per
// outer iteration (objective, violation, scaled dual infeasibility), and
// the SolveSettings it ran with, appended to the plugin's own options in
// result->settings.
void Solve(Nlp& nlp, const SolveSettings& settings, const Options& options,
           InnerSolver& inner, SolveResult* result);

std::string FormatDouble(double v);

}  // namespace trajbench::al

#endif  // TRAJBENCH_PLUGINS_SOLVERS_COMMON_AUGMENTED_LAGRANGIAN_H_
