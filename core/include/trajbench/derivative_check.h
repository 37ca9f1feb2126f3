// Central-difference checks of the exact derivatives that problems and NLPs
// provide. Tests run them for every problem and every transcription.
//
// Error measure, per entry (i, j): |exact - fd| / s_ij with the central
// difference  fd = (F_i(z + h e_j) - F_i(z - h e_j)) / (2 h),  h = step *
// max(1, |z_j|), and the scale
//
//   s_ij = max(1, |exact|, |fd|, sqrt(eps) |F_i| / h),
//
// |F_i| the larger of |F_i(z +- h e_j)| (for the Hessians, which are
// checked against differences of sums of gradient terms, the sum of the
// terms' absolute values: a sum that cancels carries the rounding of its
// terms). The difference's truncation error
// is O(h^2) and its rounding error about eps |F_i| / h: a function of size
// 1e4 (the marionette's accelerations k/m * metres) leaves 2e-6 absolute
// in every difference at h = 1e-6, whatever the size of the derivative.
// The last term of s_ij puts that rounding at sqrt(eps) = 1.5e-8 on the
// measure, for any size of F; for |F_i| <= h / sqrt(eps) (67 at the
// default step) it is inactive and the measure is relative to max(1, |fd|).
// So a tolerance tol detects an error of more than tol / sqrt(eps) (67 at
// 1e-6) times the difference's own rounding error, and no less: with the
// default step 1e-6, a correct derivative of a well-scaled function agrees
// to about 1e-8.
//
// Truncation: each column is also differenced at 2h. Where D(2h) - D(h)
// (= 3 c h^2 for D(h) = D + c h^2) exceeds 100 eps |F_i| / h, the
// difference is truncation-dominated (stiff terms such as the Goddard
// rocket's drag) and fd is the Richardson extrapolation (4 D(h) - D(2h))
// / 3, exact to O(h^4); otherwise fd = D(h), since extrapolating a
// rounding-limited difference amplifies its rounding.
#ifndef TRAJBENCH_DERIVATIVE_CHECK_H_
#define TRAJBENCH_DERIVATIVE_CHECK_H_

#include <string>
#include <vector>

#include "trajbench/nlp.h"
#include "trajbench/problem.h"

namespace trajbench {

struct DerivativeCheckOptions {
  double step = 1e-6;
  double tolerance = 1e-6;  // On the error measure above.
};

struct DerivativeCheckReport {
  double max_error = 0.0;  // Largest error measure over all entries checked.
  std::string worst;       // Which entry, with both values; empty if none.
  int entries_checked = 0;
  bool ok = true;       // max_error <= tolerance and every eval succeeded.
  std::string failure;  // An evaluation that failed, if any.

  // Merges another report into this one.
  void Merge(const DerivativeCheckReport& other);
  std::string Summary() const;
};

// Checks df/dz, dL/dz, dc/dz, the point Hessian (with weights mu, w, nu) and
// the terminal cost's gradient and Hessian at one point (t, x, u).
DerivativeCheckReport CheckProblemDerivatives(
    const Problem& problem, double t, const std::vector<double>& x,
    const std::vector<double>& u, const std::vector<double>& mu, double w,
    const std::vector<double>& nu, const DerivativeCheckOptions& options = {});

// Checks grad f and the Jacobian of g (against all m x n central
// differences: an entry missing from the structure is an error too) and, if
// the NLP has one, the Hessian of the Lagrangian (lower triangle, against
// differences of obj_factor grad f + J^T lambda) at the point z.
DerivativeCheckReport CheckNlpDerivatives(
    Nlp& nlp, const std::vector<double>& z, double obj_factor,
    const std::vector<double>& lambda,
    const DerivativeCheckOptions& options = {});

}  // namespace trajbench

#endif  // TRAJBENCH_DERIVATIVE_CHECK_H_
