// Newton's method with a line search, in the augmented Lagrangian loop of
// plugins/solvers/common/augmented_lagrangian.h (shared with
// gradient-descent).
//
// Each step solves  H d = -grad phi  with H the Hessian of the augmented
// Lagrangian phi: the NLP's exact Hessian of the Lagrangian with the
// multiplier estimates mu, plus the Gauss-Newton part rho J_A^T J_A of the
// penalty (hessian=exact), or without the constraints' curvature
// sum_i mu_i hess g_i (hessian=gauss-newton: Gauss-Newton on the
// augmented Lagrangian's sum of squares, keeping hess f, which is J_r^T J_r
// itself for a least-squares objective with affine residuals such as
// quadratic tracking terms). H is kept positive definite by adding delta I
// until a sparse LDL^T (Eigen's SimplicialLDLT, pattern analysed once) has a
// positive diagonal, with delta raised and lowered as in Ipopt's inertia
// correction (Waechter and Biegler 2006, section 3.1; N&W section 3.4).
//
// Bounds: the projected Newton method of Bertsekas (1982): variables at (or
// within eps of) a bound with the gradient pushing outward are fixed (their
// rows and columns of H become the identity, so their step is -grad), the
// others take the Newton step, and the step is cut along the projection arc
// by the Armijo rule. An evaluation error at a trial point cuts the step.
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>

#include "augmented_lagrangian.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

class NewtonInner final : public al::InnerSolver {
 public:
  NewtonInner(bool exact, double c1, double beta, double delta_init)
      : exact_(exact), c1_(c1), beta_(beta), delta_init_(delta_init) {}

  al::InnerResult Minimize(al::Subproblem& phi_fn, Eigen::VectorXd* z,
                           double omega, int max_iterations,
                           const al::Deadline& deadline) override {
    al::InnerResult r;
    const int n = phi_fn.n();
    if (!analysed_) {
      h_ = phi_fn.hessian_pattern();
      ldlt_.analyzePattern(h_);
      analysed_ = true;
    }
    grad_.resize(n);
    trial_.resize(n);
    d_.resize(n);
    fixed_.assign(n, 0);
    double phi = 0.0;
    auto fail = [&](EvalStatus s) {
      r.stop = s == EvalStatus::kFatal ? al::InnerStop::kFatal
                                       : al::InnerStop::kEvalError;
      r.message = phi_fn.error();
      return r;
    };
    EvalStatus s = phi_fn.Gradient(z->data(), &phi, grad_.data());
    if (s != EvalStatus::kOk) return fail(s);
    const Eigen::VectorXd& lo = phi_fn.lower();
    const Eigen::VectorXd& hi = phi_fn.upper();
    for (;;) {
      const double pg = al::ProjectedGradientNorm(*z, grad_, lo, hi);
      if (al::InnerStops(pg <= omega, max_iterations, deadline, &r)) return r;
      // Bertsekas's eps-active set.
      const double eps = std::min(1e-3, pg);
      for (int j = 0; j < n; ++j) {
        fixed_[j] = lo[j] == hi[j] ||
                    ((*z)[j] <= lo[j] + eps && grad_[j] > 0) ||
                    ((*z)[j] >= hi[j] - eps && grad_[j] < 0);
      }
      bool have_direction = false;
      s = phi_fn.Hessian(z->data(), exact_, &h_);
      if (s == EvalStatus::kFatal) return fail(s);
      if (s == EvalStatus::kOk) have_direction = NewtonDirection();
      if (!have_direction || grad_.dot(d_) >= 0) d_ = -grad_;
      al::LineSearchResult ls = al::ProjectedArmijo(phi_fn, d_, grad_, 1.0, c1_,
                                                    beta_, z, &phi, &trial_);
      if (ls.stop != al::InnerStop::kConverged) {
        r.stop = ls.stop;
        r.message = phi_fn.error();
        return r;
      }
      ++r.iterations;
      s = phi_fn.Gradient(z->data(), &phi, grad_.data());
      if (s != EvalStatus::kOk) return fail(s);
    }
  }

  double last_delta() const { return delta_last_; }

 private:
  // Fixes the fixed_ rows and columns of h_ to the identity, regularizes
  // and solves h_ d = -grad. False if no delta up to 1e20 made it positive
  // definite.
  bool NewtonDirection() {
    const int n = static_cast<int>(h_.cols());
    double* v = h_.valuePtr();
    const int* outer = h_.outerIndexPtr();
    const int* inner = h_.innerIndexPtr();
    for (int c = 0; c < n; ++c) {
      for (int k = outer[c]; k < outer[c + 1]; ++k) {
        const int row = inner[k];
        if (fixed_[row] || fixed_[c]) v[k] = row == c ? 1.0 : 0.0;
      }
    }
    // The diagonal is the first entry of each column of the lower pattern.
    diag_.resize(n);
    for (int c = 0; c < n; ++c) diag_[c] = v[outer[c]];
    auto try_delta = [&](double delta) {
      for (int c = 0; c < n; ++c) {
        v[outer[c]] = diag_[c] + (fixed_[c] ? 0.0 : delta);
      }
      ldlt_.factorize(h_);
      if (ldlt_.info() != Eigen::Success) return false;
      const auto& dd = ldlt_.vectorD();
      for (int j = 0; j < n; ++j) {
        if (!(dd[j] > 0) || !std::isfinite(dd[j])) return false;
      }
      return true;
    };
    // Ipopt's rule: try delta = 0, then start from a third of the last
    // delta (or delta_init), and multiply by 8 (100 the first time) until
    // the factor is positive definite.
    bool ok = try_delta(0.0);
    double delta = 0.0;
    if (!ok) {
      delta =
          delta_last_ == 0 ? delta_init_ : std::max(1e-20, delta_last_ / 3.0);
      while (!(ok = try_delta(delta)) && delta < 1e20) {
        delta *= delta_last_ == 0 ? 100.0 : 8.0;
      }
    }
    if (!ok) return false;
    delta_last_ = delta;
    d_ = ldlt_.solve(-grad_);
    return d_.allFinite();
  }

  bool exact_;
  double c1_, beta_, delta_init_;
  double delta_last_ = 0.0;
  bool analysed_ = false;
  Eigen::SparseMatrix<double> h_;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower> ldlt_;
  Eigen::VectorXd grad_, trial_, d_, diag_;
  std::vector<char> fixed_;
};

class Newton final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "newton";
    m.version = "1.1";
    m.backend_version = "Eigen " TRAJBENCH_EIGEN_VERSION " SimplicialLDLT";
    m.description =
        "Newton's method with Armijo line search and a regularized exact "
        "(or Gauss-Newton) Hessian; bounds by projected Newton, "
        "constraints by an augmented Lagrangian";
    m.capabilities = kNeedsExactHessian;
    m.options = al::Options::Specs(200);
    // Newton steps need c1 < 1/2 to accept the unit step near a minimizer
    // (Nocedal and Wright, theorem 3.6).
    for (OptionSpec& o : m.options) {
      if (o.name == "armijo_c1") o.maximum = 0.5;
    }
    m.options.push_back({"hessian",
                         OptionType::kString,
                         "exact",
                         "exact: the Lagrangian's Hessian plus rho J^T J; "
                         "gauss-newton: without the constraints' curvature",
                         {"exact", "gauss-newton"}});
    m.options.push_back({.name = "regularization_initial",
                         .type = OptionType::kDouble,
                         .default_value = "1e-4",
                         .description = "the first delta tried when H is not "
                                        "positive definite",
                         .minimum = 0,
                         .minimum_open = true});
    return m;
  }

  explicit Newton(const Options& options)
      : options_(options), al_(al::Options::From(options)) {}

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override {
    for (const auto& [k, v] : options_.values()) {
      result->settings.emplace_back(k, v);
    }
    if (!nlp.has_hessian()) {
      result->status = SolveStatus::kError;
      result->native_message =
          "newton needs the NLP's Hessian of the Lagrangian, which this NLP "
          "does not provide";
      return;
    }
    NewtonInner inner(options_.GetString("hessian") == "exact",
                      options_.GetDouble("armijo_c1"),
                      options_.GetDouble("backtracking_factor"),
                      options_.GetDouble("regularization_initial"));
    al::Solve(nlp, settings, al_, inner, result);
  }

 private:
  Options options_;
  al::Options al_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::Newton);
