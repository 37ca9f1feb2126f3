// The KKT residuals of an NLP (nlp.h) at a point: the one measure of
// optimality the harness applies to every solver, and that a solver plugin
// without multipliers of its own may use to decide its status.
//
// Sign convention (Ipopt's): at a KKT point
//   grad f(z) + J(z)^T lambda - z_lower + z_upper = 0,
//   z_lower, z_upper >= 0, lambda_i >= 0 where g_i is at its upper bound and
//   <= 0 where it is at its lower bound,
// with complementarity between each multiplier and the distance to its bound.
//
// Scaling (Waechter and Biegler 2006, section 2, eq. (5)-(6), s_max = 100):
//   s_d = max(s_max, (||lambda||_1 + ||z_lower||_1 + ||z_upper||_1) / (m + n))
//         / s_max,
//   s_c = max(s_max, (||z_lower||_1 + ||z_upper||_1) / n) / s_max;
// stationarity is divided by s_d and complementarity by s_c, so that large
// multipliers (a degenerate point) do not make the test unmeetable.
#ifndef TRAJBENCH_KKT_H_
#define TRAJBENCH_KKT_H_

#include <cmath>
#include <string>
#include <vector>

#include "trajbench/nlp.h"

namespace trajbench {

struct KktResiduals {
  // max(0, z_l - z, z - z_u, g_l - g, g - g_u), inf-norm, unscaled.
  double primal = NAN;
  // ||grad f + J^T lambda - z_lower + z_upper||_inf, together with any
  // multiplier of the wrong sign (a dual infeasibility), divided by s_d.
  double stationarity = NAN;
  // max |multiplier * distance to its bound|, divided by s_c.
  double complementarity = NAN;
  double scale_d = NAN, scale_c = NAN;
  // Whose multipliers: "solver" (as given) or "least_squares" (estimated).
  std::string multipliers;
  // Why the residuals could not be computed (an evaluation failed), or
  // empty. Then the figures are NaN.
  std::string error;
};

// The residuals at z (n entries). With `given` non-null and non-empty (and
// of the right sizes), the solver's multipliers are used; the bound
// multipliers of fixed variables (z_l == z_u) are recomputed from
// stationarity, since their sign is free and solvers treat such variables
// as parameters. Otherwise the least-squares multipliers over the active
// set: equality rows, and inequality sides and variable bounds within
// active_tolerance * max(1, |value|) of the point, i.e.
//   lambda_A = argmin || (grad f + J_A^T lambda_A)_F ||_2
// over the free variables F, the active bounds' multipliers absorbing the
// other components. Evaluates grad f, g and the Jacobian once each. Not
// thread-safe (it evaluates the NLP).
KktResiduals ComputeKkt(Nlp& nlp, const double* z, const Multipliers* given,
                        double active_tolerance);

}  // namespace trajbench

#endif  // TRAJBENCH_KKT_H_
