// A sparse NLP for every transcription whose constraints are linear in the
// point states and in h * f at evaluation sites: direct transcription
// (Euler, trapezoid, midpoint) and separated Hermite-Simpson. One engine
// computes values, exact sparse Jacobians and exact sparse Hessians,
// including a free final time; a transcription only describes its layout.
//
// Layout. The variables are the states and controls at P points,
// z_p = (x_p, u_p) of w = nx + nu entries, stored point after point, then
// t_f last if the final time is free. With S = t_f - t_0, point p sits at
// t_p = t_0 + tau_p S. A site s evaluates f, L (and, if it is a path site,
// c) at t_s = t_0 + tau_s S and y_s = a0 z_p0 + a1 z_p1 (a one-point site has
// p1 = -1). Constraint block r (nx rows) is
//
//   D_r = sum_{state terms} coef * x_p + S * sum_{rate terms} coef * f_s,
//
// so that h = dtau * S enters through the coefficients. The objective is
// S sum_s quad_s L_s + Phi(t_f, x_{P-1}) and path constraints
// c(t_s, y_s) <= 0 hold at the path sites.
//
// Second derivatives. With the block multipliers lambda_r, the weight of
// f_s in the Lagrangian is S m_s, m_s = sum coef lambda_r, so every site
// contributes G_s = S psi_s(y_s, t_s) + nu_s^T c_s with
// psi_s = m_s^T f_s + sigma quad_s L_s. Its Hessian in (z, t_f) follows from
// the point Hessian H_s of G_s in (y, t) (Problem::PointHessian):
//   d2G/dy2 = H_yy,  d2G/dy dt_f = psi_y + tau_s H_yt,
//   d2G/dt_f^2 = 2 tau_s psi_t + tau_s^2 H_tt,
// and chain rule through the linear map y_s = a0 z_p0 + a1 z_p1.
//
// Multipliers in time (ToDuals). In the Lagrangian the rates f_s weigh
// S m_s, where a smooth costate p weighs them S quad_s p(t_s) (the
// quadrature of p^T f), so p(t_s) = m_s / quad_s at every site with rate
// terms: for Radau this is the costate estimate lambda_i / w_i of Garg et
// al. (2010, Automatica 46(11), 1843-1851). A new NLP takes the block
// multipliers that make m_s = quad_s p(t_s) hold at its sites, by least
// squares where they outnumber the blocks; where the rates do not determine
// the blocks (Legendre-Gauss, whose end rows have no site of their own) it
// has no map. Path multipliers and the bound multipliers of the inner
// points are densities per second (by the site's quad, by the points'
// trapezoid weights); the first and last point's, and t_f's, carry over as
// they are.
#ifndef TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_COLLOCATION_NLP_H_
#define TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_COLLOCATION_NLP_H_

#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "trajbench/nlp.h"
#include "trajbench/problem.h"

namespace trajbench::collocation {

struct Site {
  double tau = 0.0;  // Normalized time.
  int p0 = 0;
  double a0 = 1.0;
  int p1 = -1;  // -1: a one-point site.
  double a1 = 0.0;
  double quad = 0.0;  // Running-cost weight per unit S.
  bool path = false;  // Path constraints hold here.
};

struct StateTerm {
  int block, point;
  double coef;
};
struct RateTerm {
  int block, site;
  double coef;  // Per unit S.
};

struct Layout {
  int num_points = 0;
  std::vector<double> point_tau;  // num_points, increasing.
  std::vector<Site> sites;
  int num_blocks = 0;
  std::vector<StateTerm> state_terms;
  std::vector<RateTerm> rate_terms;
  // Points whose control the scheme does not use (no site evaluates it):
  // fixed, lower bound = upper bound, at the guess's control there clamped
  // into the control bounds, instead of a free direction of the NLP.
  std::vector<int> pinned_controls;
};

// Builds the trajectory of the method from a point z: knot times, the
// point values, and the S the point implies.
using TrajectoryBuilder =
    std::function<EvalStatus(const Problem& problem, const double* z, double t0,
                             double span, Trajectory* out, std::string* error)>;

// Starts `out` with the knots of a method: the points `knot_points` of z at
// t_0 + tau_p S, their states and controls, and (if with_xdot) x'_k =
// f(t_k, x_k, u_k). Interpolants and constraint times are the caller's.
EvalStatus FillKnots(const Problem& problem, const double* z, double t0,
                     double span, const std::vector<double>& point_tau,
                     const std::vector<int>& knot_points, bool with_xdot,
                     Trajectory* out, std::string* error);

class CollocationNlp final : public TranscribedNlp {
 public:
  // The guess gives the initial point (its interpolant at every point time)
  // and, for a free final time, the initial t_f.
  CollocationNlp(const Problem& problem, Layout layout, const Trajectory& guess,
                 TrajectoryBuilder builder);

  NlpDims dims() const noexcept override { return dims_; }
  void Bounds(double* zl, double* zu, double* gl,
              double* gu) const noexcept override;
  void InitialPoint(double* z) const noexcept override;
  void JacobianStructure(int* rows, int* cols) const noexcept override;
  bool has_hessian() const noexcept override { return true; }
  void HessianStructure(int* rows, int* cols) const noexcept override;
  EvalStatus EvalF(const double* z, double* f) noexcept override;
  EvalStatus EvalGradF(const double* z, double* g) noexcept override;
  EvalStatus EvalG(const double* z, double* g) noexcept override;
  EvalStatus EvalJacobian(const double* z, double* v) noexcept override;
  EvalStatus EvalHessian(const double* z, double sigma, const double* lambda,
                         double* v) noexcept override;
  const char* last_error() const noexcept override { return error_.c_str(); }
  EvalStatus ToTrajectory(const double* z,
                          Trajectory* out) const noexcept override;
  bool ToDuals(const double* z, const Multipliers& m,
               Duals* out) const noexcept override;
  bool InitialMultipliers(Multipliers* m) const noexcept override;

  int width() const { return w_; }

 private:
  double Span(const double* z) const;
  // y_s and t_s into the site workspace.
  void SiteInput(const double* z, int s, double span);
  // f (with Jacobian if asked), L (with gradient if asked) at every site.
  EvalStatus EvalSites(const double* z, bool derivatives);
  EvalStatus Fail(EvalStatus s);
  int PathRow(int path_index) const;
  // The weights of the multiplier map: per site with rate terms its quad
  // (or, where it has none, the sum of its |coef|); per path site its quad
  // (or its trapezoid weight among the path sites); per point its
  // trapezoid weight. All per unit S.
  void DualWeights();
  // The block multipliers whose rates best give b (nx per rate site):
  // false if the rates do not determine them.
  bool BlocksFromRates(const std::vector<double>& b,
                       std::vector<double>* lambda) const;
  // The initial multipliers from the guess's Duals.
  void StartMultipliers(const Duals& duals, double span);
  // Offset of the dense nx x w Jacobian block (block r, point p).
  int JacOffset(int r, int p) const;
  // Offset of the Hessian block (p_hi, p_lo), p_hi >= p_lo.
  int HessOffset(int hi, int lo) const;

  const Problem& problem_;
  const ProblemInfo& info_;
  Layout layout_;
  TrajectoryBuilder builder_;
  int nx_, nu_, nc_, w_, nz_;
  bool free_;
  int t_index_;  // Index of t_f in z, or -1.
  double t0_, fixed_span_;
  NlpDims dims_;
  std::vector<double> z0_;
  std::vector<int> path_sites_;       // Site index of each path site.
  std::vector<int> site_path_index_;  // Path-site number of each site, or -1.
  std::vector<std::vector<int>> site_rate_terms_;  // Rate terms per site.
  // Jacobian structure: per block, the points it touches, with offsets.
  std::vector<std::map<int, int>> jac_blocks_;
  int jac_t_offset_ = 0;  // First entry of the t_f column (one per row).
  int jac_path_offset_ = 0;
  // Hessian structure.
  std::map<std::pair<int, int>, int> hess_blocks_;
  std::vector<int> hess_t_points_;     // Points with a t_f-row block.
  std::map<int, int> hess_t_offsets_;  // Point -> offset of its w entries.
  int hess_tt_offset_ = -1;
  // Per site, the offsets its Hessian goes to (looked up once, not per
  // evaluation): the diagonal blocks of p0 and p1, the (p_hi, p_lo) block,
  // and the t_f rows of p0 and p1 (-1 where there is none).
  std::vector<int> site_diag_, site_cross_, site_t_;
  // The Jacobian offsets of the state terms, and of the rate terms' points
  // (2 per term: p0, p1; -1 where there is none).
  std::vector<int> state_term_offset_, rate_term_offset_;
  std::vector<int> rate_sites_;  // Sites with rate terms, in site order.
  std::vector<int> rate_row_;    // Per site, its index in rate_sites_ or -1.
  std::vector<double> rate_weight_, path_weight_, point_weight_;
  Multipliers m0_;  // From the guess's Duals; empty without.
  // Workspace, allocated once.
  std::vector<double> y_, ts_, f_, fjac_, l_, lgrad_, c_, cjac_, h_, th_, tg_,
      m_, psi_;
  mutable std::string error_;
};

}  // namespace trajbench::collocation

#endif  // TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_COLLOCATION_NLP_H_
