// Central-difference checks of the exact derivatives that problems and NLPs
// provide. Tests run them for every problem and every transcription.
//
// Error measure, per entry: |exact - fd| / max(1, |fd|), with the central
// difference  fd = (F(z + h e_j) - F(z - h e_j)) / (2 h),  h = step *
// max(1, |z_j|). Its truncation error is O(h^2) and its rounding error
// O(eps / h), so with the default step 1e-6 a correct derivative agrees to
// about 1e-8 relative for well-scaled functions.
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
