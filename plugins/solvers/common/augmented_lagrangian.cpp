#include "augmented_lagrangian.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace trajbench::al {
namespace {

double Clamp(double v, double lo, double hi) {
  return std::min(std::max(v, lo), hi);
}

// The native outcome of the outer loop (SolveResult::native_code).
enum class Outcome {
  kConverged = 0,
  kPenaltyLimitAcceptable = 1,
  kPenaltyLimitInfeasible = 2,
  kIterationLimit = 3,
  kTimeLimit = 4,
  kStalledAcceptable = 5,
  kStalled = 6,
  kEvalError = 7,
  kFatal = 8,
  kInfeasibleStationary = 9,
};

}  // namespace

std::string FormatDouble(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

Subproblem::Subproblem(Nlp& nlp) : nlp_(nlp), dims_(nlp.dims()) {
  const int n = dims_.n, m = dims_.m;
  z_l_.resize(n);
  z_u_.resize(n);
  g_l_.resize(m);
  g_u_.resize(m);
  nlp_.Bounds(z_l_.data(), z_u_.data(), g_l_.data(), g_u_.data());
  for (int j = 0; j < n; ++j) {
    if (std::isfinite(z_l_[j]) || std::isfinite(z_u_[j])) has_bounds_ = true;
  }
  jac_rows_.resize(dims_.nnz_jac);
  jac_cols_.resize(dims_.nnz_jac);
  nlp_.JacobianStructure(jac_rows_.data(), jac_cols_.data());
  jac_values_.setZero(dims_.nnz_jac);
  g_.setZero(m);
  grad_f_.setZero(n);
  scratch_.setZero(n);
  infeasibility_gradient_.setZero(n);
  violation_.setZero(m);
  lambda_.setZero(m);
  mu_.setZero(m);
  zero_m_.setZero(m);
  active_.assign(m, 0);

  // Jacobian entries grouped by row.
  row_start_.assign(m + 1, 0);
  for (int r : jac_rows_) ++row_start_[r + 1];
  for (int i = 0; i < m; ++i) row_start_[i + 1] += row_start_[i];
  row_entries_.resize(dims_.nnz_jac);
  std::vector<int> fill(row_start_.begin(), row_start_.end() - 1);
  for (int k = 0; k < dims_.nnz_jac; ++k) {
    row_entries_[fill[jac_rows_[k]]++] = k;
  }

  // The fixed lower-triangular pattern of hess phi.
  std::vector<Eigen::Triplet<double>> entries;
  for (int j = 0; j < n; ++j) entries.emplace_back(j, j, 0.0);
  if (nlp_.has_hessian()) {
    hess_rows_.resize(dims_.nnz_hess);
    hess_cols_.resize(dims_.nnz_hess);
    nlp_.HessianStructure(hess_rows_.data(), hess_cols_.data());
    hess_values_.setZero(dims_.nnz_hess);
    for (int k = 0; k < dims_.nnz_hess; ++k) {
      entries.emplace_back(std::max(hess_rows_[k], hess_cols_[k]),
                           std::min(hess_rows_[k], hess_cols_[k]), 0.0);
    }
  }
  pair_start_.assign(m + 1, 0);
  for (int i = 0; i < m; ++i) {
    for (int a = row_start_[i]; a < row_start_[i + 1]; ++a) {
      for (int b = row_start_[i]; b < row_start_[i + 1]; ++b) {
        const int ka = row_entries_[a], kb = row_entries_[b];
        if (jac_cols_[ka] < jac_cols_[kb]) continue;
        pair_a_.push_back(ka);
        pair_b_.push_back(kb);
        entries.emplace_back(jac_cols_[ka], jac_cols_[kb], 0.0);
      }
    }
    pair_start_[i + 1] = static_cast<int>(pair_a_.size());
  }
  pattern_.resize(n, n);
  pattern_.setFromTriplets(entries.begin(), entries.end());
  pattern_.makeCompressed();
  auto slot = [&](int r, int c) {
    const int* begin = pattern_.innerIndexPtr() + pattern_.outerIndexPtr()[c];
    const int* end = pattern_.innerIndexPtr() + pattern_.outerIndexPtr()[c + 1];
    return static_cast<int>(std::lower_bound(begin, end, r) -
                            pattern_.innerIndexPtr());
  };
  hess_slot_.resize(hess_rows_.size());
  for (size_t k = 0; k < hess_rows_.size(); ++k) {
    hess_slot_[k] = slot(std::max(hess_rows_[k], hess_cols_[k]),
                         std::min(hess_rows_[k], hess_cols_[k]));
  }
  pair_slot_.resize(pair_a_.size());
  for (size_t p = 0; p < pair_a_.size(); ++p) {
    pair_slot_[p] = slot(jac_cols_[pair_a_[p]], jac_cols_[pair_b_[p]]);
  }
}

void Subproblem::SetMultipliers(const Eigen::VectorXd& lambda, double rho) {
  lambda_ = lambda;
  rho_ = rho;
}

EvalStatus Subproblem::Check(EvalStatus s, const char* what) {
  if (s != EvalStatus::kOk) {
    error_ = std::string(what) + ": " + nlp_.last_error();
  }
  return s;
}

// d, mu and the active set from g_, lambda_, rho_.
void Subproblem::UpdateShift() {
  for (int i = 0; i < dims_.m; ++i) {
    const double shifted = g_[i] + lambda_[i] / rho_;
    const double p = Clamp(shifted, g_l_[i], g_u_[i]);
    mu_[i] = rho_ * (shifted - p);
    // P_i is at a bound: psi_i is quadratic in g here.
    active_[i] = (g_l_[i] == g_u_[i] || shifted != p) ? 1 : 0;
  }
}

EvalStatus Subproblem::Value(const double* z, double* phi) {
  EvalStatus s = Check(nlp_.EvalF(z, &f_), "f");
  if (s != EvalStatus::kOk) return s;
  if (dims_.m > 0) {
    s = Check(nlp_.EvalG(z, g_.data()), "g");
    if (s != EvalStatus::kOk) return s;
  }
  UpdateShift();
  double value = f_;
  for (int i = 0; i < dims_.m; ++i) {
    const double d = mu_[i] / rho_;
    value += 0.5 * rho_ * d * d - lambda_[i] * lambda_[i] / (2 * rho_);
  }
  if (!std::isfinite(value)) {
    error_ =
        "the augmented Lagrangian is not finite (f = " + FormatDouble(f_) + ")";
    return EvalStatus::kEvalError;
  }
  *phi = value;
  return EvalStatus::kOk;
}

EvalStatus Subproblem::Gradient(const double* z, double* phi, double* grad) {
  EvalStatus s = Value(z, phi);
  if (s != EvalStatus::kOk) return s;
  s = Check(nlp_.EvalGradF(z, grad_f_.data()), "grad f");
  if (s != EvalStatus::kOk) return s;
  Eigen::Map<Eigen::VectorXd> out(grad, dims_.n);
  out = grad_f_;
  if (dims_.m > 0) {
    s = Check(nlp_.EvalJacobian(z, jac_values_.data()), "Jacobian");
    if (s != EvalStatus::kOk) return s;
    for (int k = 0; k < dims_.nnz_jac; ++k) {
      out[jac_cols_[k]] += jac_values_[k] * mu_[jac_rows_[k]];
    }
  }
  if (!out.allFinite()) {
    error_ = "the gradient of the augmented Lagrangian is not finite";
    return EvalStatus::kEvalError;
  }
  return EvalStatus::kOk;
}

EvalStatus Subproblem::Hessian(const double* z, bool constraint_curvature,
                               Eigen::SparseMatrix<double>* h) {
  double* values = h->valuePtr();
  std::fill(values, values + h->nonZeros(), 0.0);
  if (nlp_.has_hessian()) {
    EvalStatus s =
        Check(nlp_.EvalHessian(
                  z, 1.0, constraint_curvature ? mu_.data() : zero_m_.data(),
                  hess_values_.data()),
              "Hessian");
    if (s != EvalStatus::kOk) return s;
    for (size_t k = 0; k < hess_slot_.size(); ++k) {
      values[hess_slot_[k]] += hess_values_[k];
    }
  }
  // rho J_A^T J_A, row by row over the precomputed pairs.
  for (int i = 0; i < dims_.m; ++i) {
    if (!active_[i]) continue;
    for (int p = pair_start_[i]; p < pair_start_[i + 1]; ++p) {
      values[pair_slot_[p]] +=
          rho_ * jac_values_[pair_a_[p]] * jac_values_[pair_b_[p]];
    }
  }
  for (int k = 0; k < h->nonZeros(); ++k) {
    if (!std::isfinite(values[k])) {
      error_ = "the Hessian of the augmented Lagrangian is not finite";
      return EvalStatus::kEvalError;
    }
  }
  return EvalStatus::kOk;
}

double Subproblem::Violation() const {
  double v = 0.0;
  for (int i = 0; i < dims_.m; ++i) {
    v = std::max({v, g_l_[i] - g_[i], g_[i] - g_u_[i]});
  }
  return v;
}

double Subproblem::Residual() const {
  double r = 0.0;
  for (int i = 0; i < dims_.m; ++i) {
    const double p = Clamp(g_[i] + lambda_[i] / rho_, g_l_[i], g_u_[i]);
    r = std::max(r, std::abs(g_[i] - p));
  }
  return r;
}

double Subproblem::InfeasibilityStationarity(const Eigen::VectorXd& z) {
  for (int i = 0; i < dims_.m; ++i) {
    violation_[i] = g_[i] - Clamp(g_[i], g_l_[i], g_u_[i]);
  }
  const double v = violation_.lpNorm<Eigen::Infinity>();
  if (!(v > 0)) return NAN;
  infeasibility_gradient_.setZero();
  for (int k = 0; k < dims_.nnz_jac; ++k) {
    infeasibility_gradient_[jac_cols_[k]] +=
        jac_values_[k] * violation_[jac_rows_[k]];
  }
  return ProjectedGradientNorm(z, infeasibility_gradient_, z_l_, z_u_) / v;
}

Deadline::Deadline(double seconds)
    : active_(seconds > 0),
      end_(std::chrono::steady_clock::now() +
           std::chrono::duration_cast<std::chrono::steady_clock::duration>(
               std::chrono::duration<double>(active_ ? seconds : 0.0))) {}

bool Deadline::Passed() const {
  return active_ && std::chrono::steady_clock::now() >= end_;
}

bool InnerStops(bool converged, int max_iterations, const Deadline& deadline,
                InnerResult* r) {
  if (converged) {
    r->stop = InnerStop::kConverged;
  } else if (r->iterations >= max_iterations) {
    r->stop = InnerStop::kIterationLimit;
  } else if (deadline.Passed()) {
    r->stop = InnerStop::kTimeLimit;
  } else {
    return false;
  }
  return true;
}

std::vector<OptionSpec> Options::Specs(int default_max_inner_iterations) {
  return {
      // The line search of both solvers (Nocedal and Wright, 3.1).
      {.name = "armijo_c1",
       .type = OptionType::kDouble,
       .default_value = "1e-4",
       .description = "c1 of the sufficient-decrease condition (N&W 3.4)",
       .minimum = 0,
       .maximum = 1,
       .minimum_open = true,
       .maximum_open = true},
      {.name = "backtracking_factor",
       .type = OptionType::kDouble,
       .default_value = "0.5",
       .description =
           "the trial step is multiplied by this until it decreases enough",
       .minimum = 0,
       .maximum = 1,
       .minimum_open = true,
       .maximum_open = true},
      {.name = "max_inner_iterations",
       .type = OptionType::kInt,
       .default_value = std::to_string(default_max_inner_iterations),
       .description = "steps per augmented-Lagrangian subproblem (the total "
                      "is SolveSettings::max_iterations)",
       .minimum = 1},
      {.name = "initial_penalty",
       .type = OptionType::kDouble,
       .default_value = "10",
       .description = "rho_0 of the augmented Lagrangian",
       .minimum = 0,
       .minimum_open = true},
      {.name = "penalty_growth",
       .type = OptionType::kDouble,
       .default_value = "10",
       .description = "rho is multiplied by this when the residual does not "
                      "fall below eta_k (N&W Algorithm 17.4)",
       .minimum = 1,
       .minimum_open = true},
      {"max_penalty",
       OptionType::kDouble,
       "1e10",
       "beyond this rho the problem is declared locally infeasible",
       {}},
      {"acceptable_tolerance",
       OptionType::kDouble,
       "1e-6",
       "a stalled or penalty-limited run whose violation (and, when "
       "stalled, scaled dual infeasibility) is below this is acceptable",
       {}},
      {.name = "max_restarts",
       .type = OptionType::kInt,
       .default_value = "5",
       .description =
           "restarts from the initial point, with the penalty raised by "
           "penalty_growth, when a subproblem ends at an infeasible "
           "stationary point of the infeasibility; then infeasible",
       .minimum = 0},
  };
}

Options Options::From(const trajbench::Options& o) {
  Options a;
  a.max_inner_iterations = o.GetInt("max_inner_iterations");
  a.initial_penalty = o.GetDouble("initial_penalty");
  a.penalty_growth = o.GetDouble("penalty_growth");
  a.max_penalty = o.GetDouble("max_penalty");
  a.acceptable_tolerance = o.GetDouble("acceptable_tolerance");
  a.max_restarts = o.GetInt("max_restarts");
  // Each option's own interval is declared in Specs() and checked by the
  // host; what relates two options is checked here.
  if (!(a.max_penalty >= a.initial_penalty)) {
    throw OptionError("max_penalty must be at least initial_penalty");
  }
  return a;
}

void Project(const Eigen::VectorXd& lo, const Eigen::VectorXd& hi,
             Eigen::VectorXd* z) {
  *z = z->cwiseMax(lo).cwiseMin(hi);
}

double ProjectedGradientNorm(const Eigen::VectorXd& z,
                             const Eigen::VectorXd& grad,
                             const Eigen::VectorXd& lo,
                             const Eigen::VectorXd& hi) {
  double r = 0.0;
  for (Eigen::Index j = 0; j < z.size(); ++j) {
    r = std::max(r, std::abs(Clamp(z[j] - grad[j], lo[j], hi[j]) - z[j]));
  }
  return r;
}

LineSearchResult ProjectedArmijo(Subproblem& phi_fn, const Eigen::VectorXd& p,
                                 const Eigen::VectorXd& grad, double alpha0,
                                 double c1, double beta, Eigen::VectorXd* z,
                                 double* phi, Eigen::VectorXd* trial,
                                 double phi_ref) {
  const double reference = std::isnan(phi_ref) ? *phi : phi_ref;
  LineSearchResult r;
  const double scale = std::max(1.0, z->lpNorm<Eigen::Infinity>());
  double alpha = alpha0;
  bool last_failed_eval = false;
  for (int k = 0; k < 80; ++k, alpha *= beta) {
    *trial = *z + alpha * p;
    Project(phi_fn.lower(), phi_fn.upper(), trial);
    const double moved = (*trial - *z).lpNorm<Eigen::Infinity>();
    if (moved <= 1e-15 * scale) break;
    const double decrease = grad.dot(*trial - *z);
    double value = 0.0;
    EvalStatus s = phi_fn.Value(trial->data(), &value);
    if (s == EvalStatus::kFatal) {
      r.stop = InnerStop::kFatal;
      return r;
    }
    last_failed_eval = s != EvalStatus::kOk;
    if (last_failed_eval) {
      ++r.eval_errors;
      continue;
    }
    bool accept = value <= reference + c1 * decrease;
    if (!accept &&
        std::abs(value - *phi) <= 1e3 * std::numeric_limits<double>::epsilon() *
                                      std::max(1.0, std::abs(*phi))) {
      double unused = 0.0;
      Eigen::VectorXd& g_t = phi_fn.scratch();
      s = phi_fn.Gradient(trial->data(), &unused, g_t.data());
      if (s == EvalStatus::kFatal) {
        r.stop = InnerStop::kFatal;
        return r;
      }
      // Hager and Zhang's approximate Wolfe conditions along the step s:
      // sigma g^T s <= g_t^T s <= (2 delta - 1) g^T s, delta = 0.1,
      // sigma = 0.9 (their defaults); g^T s = decrease < 0.
      const double slope_t = g_t.dot(*trial - *z);
      accept = s == EvalStatus::kOk && decrease < 0 &&
               slope_t >= 0.9 * decrease && slope_t <= -0.8 * decrease;
    }
    if (accept) {
      z->swap(*trial);
      *phi = value;
      r.alpha = alpha;
      r.stop = InnerStop::kConverged;
      return r;
    }
  }
  r.stop = last_failed_eval ? InnerStop::kEvalError : InnerStop::kStalled;
  return r;
}

void Solve(Nlp& nlp, const SolveSettings& settings, const Options& options,
           InnerSolver& inner, SolveResult* result) {
  const double opt_tol = settings.optimality_tolerance;
  const double feas_tol = settings.feasibility_tolerance;
  auto& rec = result->settings;
  rec.emplace_back("optimality_tolerance", FormatDouble(opt_tol));
  rec.emplace_back("feasibility_tolerance", FormatDouble(feas_tol));
  rec.emplace_back("max_iterations", std::to_string(settings.max_iterations));
  rec.emplace_back("max_wall_time", FormatDouble(settings.max_wall_time));
  rec.emplace_back("bound_handling", "projection (N&W 17.4)");
  rec.emplace_back("inner_tolerance_schedule",
                   "omega_0 = 1/rho_0, eta_0 = rho_0^-0.1 (N&W Alg. 17.4)");
  rec.emplace_back("infeasible_stationary_test",
                   "||P(z - J^T v) - z||_inf / ||v||_inf <= "
                   "optimality_tolerance, v the violation");

  Subproblem sp(nlp);
  const int n = sp.n(), m = sp.m();
  const Deadline deadline(settings.max_wall_time);
  Eigen::VectorXd z(n), grad(n);
  nlp.InitialPoint(z.data());
  // Every iterate satisfies the bounds; so does the start.
  Project(sp.lower(), sp.upper(), &z);
  const Eigen::VectorXd z0 = z;
  Eigen::VectorXd lambda = Eigen::VectorXd::Zero(m);
  double rho = options.initial_penalty;
  double omega = 1.0 / rho;
  double eta = std::pow(rho, -0.1);
  int total = 0;
  int stalls = 0;
  int restarts = 0;
  Outcome outcome = Outcome::kIterationLimit;
  std::string message;
  double f = NAN, violation = NAN, residual = NAN, dual = NAN;

  auto finish_status = [&](Outcome o, const std::string& why) {
    outcome = o;
    message = why;
  };
  // N&W Algorithm 17.4's tolerances for a new penalty rho.
  auto reset_tolerances = [&] {
    eta = std::max(std::pow(rho, -0.1), feas_tol);
    omega = std::max(1.0 / rho, opt_tol);
  };

  for (int outer = 0;; ++outer) {
    sp.SetMultipliers(lambda, rho);
    const int budget = std::max(0, std::min(options.max_inner_iterations,
                                            settings.max_iterations - total));
    const double omega_k = m == 0 ? opt_tol : std::max(omega, opt_tol);
    InnerResult ir = inner.Minimize(sp, &z, omega_k, budget, deadline);
    total += ir.iterations;
    if (ir.stop == InnerStop::kFatal) {
      finish_status(Outcome::kFatal, ir.message);
      break;
    }
    double phi = 0.0;
    EvalStatus s = sp.Gradient(z.data(), &phi, grad.data());
    if (s != EvalStatus::kOk) {
      finish_status(
          s == EvalStatus::kFatal ? Outcome::kFatal : Outcome::kEvalError,
          sp.error());
      break;
    }
    const double kept = inner.AddKeptConstraints(sp, z, &grad);
    f = sp.objective();
    violation = std::max(sp.Violation(), kept);
    residual = std::max(sp.Residual(), kept);
    const Eigen::VectorXd& mu = sp.mu();
    const double s_d =
        m == 0 ? 1.0 : std::max(100.0, mu.lpNorm<1>() / m) / 100.0;
    dual = ProjectedGradientNorm(z, grad, sp.lower(), sp.upper()) / s_d;
    result->history.push_back({total, f, violation, dual, 0.0, 0.0, 0.0});

    if (residual <= feas_tol && dual <= opt_tol) {
      lambda = mu;
      finish_status(
          Outcome::kConverged,
          "converged after " + std::to_string(outer + 1) + " outer iterations");
      break;
    }
    if (ir.stop == InnerStop::kEvalError) {
      finish_status(Outcome::kEvalError,
                    "the line search could not get past evaluation errors: " +
                        sp.error());
      break;
    }
    if (ir.stop == InnerStop::kTimeLimit || deadline.Passed()) {
      finish_status(Outcome::kTimeLimit, "time limit");
      break;
    }
    if (total >= settings.max_iterations) {
      finish_status(Outcome::kIterationLimit,
                    "iteration limit (" +
                        std::to_string(settings.max_iterations) + " steps)");
      break;
    }
    // An infeasible point where the infeasibility is stationary on the box
    // is a KKT point of the subproblem's penalty term for every rho, and
    // raising the penalty there moves nothing: the method of multipliers
    // ends at such points when it cannot reach a feasible one (the global
    // convergence theory of safeguarded augmented Lagrangians: Birgin and
    // Martinez 2014). It
    // happens on feasible NLPs too when a lightly penalized subproblem runs
    // into a degenerate corner of the box: a free final time at a lower
    // bound of 0, where every interval's length is zero and no state or
    // control enters the defects. A larger penalty from the start keeps
    // the iterates closer to the feasible set, and the penalty needed grows
    // with the grid (README, "Solvers"), so no first penalty from the
    // problem's scale fits: the method starts again from z_0 with rho
    // raised, until max_restarts.
    if (m > 0 && residual > feas_tol &&
        sp.InfeasibilityStationarity(z) <= opt_tol) {
      if (restarts >= options.max_restarts ||
          rho * options.penalty_growth > options.max_penalty) {
        finish_status(Outcome::kInfeasibleStationary,
                      "stopped at an infeasible stationary point of the "
                      "infeasibility after " +
                          std::to_string(restarts) +
                          " restarts from the initial point");
        break;
      }
      ++restarts;
      rho *= options.penalty_growth;
      reset_tolerances();
      z = z0;
      lambda.setZero();
      stalls = 0;
      continue;
    }
    // A subproblem where no step decreases phi: roundoff. Terminal when
    // nothing else can change (no constraints, or their residual is met)
    // or when it repeats.
    stalls = (ir.stop == InnerStop::kStalled) ? stalls + 1 : 0;
    if (ir.stop == InnerStop::kStalled &&
        ((ir.iterations == 0 && (m == 0 || residual <= feas_tol)) ||
         stalls >= 3)) {
      const bool ok = violation <= options.acceptable_tolerance &&
                      dual <= options.acceptable_tolerance;
      finish_status(ok ? Outcome::kStalledAcceptable : Outcome::kStalled,
                    "the line search found no decrease");
      break;
    }
    if (m == 0) continue;  // Only the inner tolerance was not yet reached.
    // N&W Algorithm 17.4 (LANCELOT): update the multipliers when the
    // residual fell enough, else raise the penalty.
    if (residual <= eta) {
      lambda = mu;
      eta = std::max(eta / std::pow(rho, 0.9), feas_tol);
      omega = std::max(omega / rho, opt_tol);
    } else {
      rho *= options.penalty_growth;
      if (rho > options.max_penalty) {
        const bool ok = violation <= options.acceptable_tolerance;
        finish_status(ok ? Outcome::kPenaltyLimitAcceptable
                         : Outcome::kPenaltyLimitInfeasible,
                      "the penalty reached max_penalty");
        break;
      }
      reset_tolerances();
    }
  }

  switch (outcome) {
    case Outcome::kConverged:
      result->status = SolveStatus::kSolved;
      break;
    case Outcome::kPenaltyLimitAcceptable:
    case Outcome::kStalledAcceptable:
      result->status = SolveStatus::kAcceptable;
      break;
    case Outcome::kPenaltyLimitInfeasible:
    case Outcome::kInfeasibleStationary:
      result->status = SolveStatus::kInfeasible;
      break;
    case Outcome::kIterationLimit:
      result->status = SolveStatus::kIterationLimit;
      break;
    case Outcome::kTimeLimit:
      result->status = SolveStatus::kTimeLimit;
      break;
    case Outcome::kStalled:
      result->status = SolveStatus::kDiverged;
      break;
    case Outcome::kEvalError:
      result->status = SolveStatus::kEvalError;
      break;
    case Outcome::kFatal:
      result->status = SolveStatus::kError;
      break;
  }
  char figures[256];
  std::snprintf(figures, sizeof figures,
                " (violation %.3g, residual %.3g, scaled dual infeasibility "
                "%.3g, rho %.3g, restarts %d)",
                violation, residual, dual, rho, restarts);
  result->native_code = static_cast<int>(outcome);
  result->native_message = message + figures;
  result->z.assign(z.data(), z.data() + n);
  result->objective = f;
  result->iterations = total;
}

}  // namespace trajbench::al
