// Steepest descent as a trajbench solver: the gradient of the objective, a
// step by backtracking (Armijo) line search (Nocedal and Wright, Numerical
// Optimization, 2nd ed., Algorithm 3.1), until the gradient vanishes. On an
// unconstrained NLP (single shooting) this is the plain direct-shooting
// loop: simulate, differentiate, step, simulate again. Bounds are kept by
// projection (the step is taken along the projection arc, Bertsekas 1976);
// general constraints go through the augmented Lagrangian outer loop of
// plugins/solvers/common/augmented_lagrangian.h, so that they hold to
// SolveSettings::feasibility_tolerance.
#include <algorithm>
#include <cmath>
#include <vector>

#include "augmented_lagrangian.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

class Descent final : public al::InnerSolver {
 public:
  Descent(double c1, double beta, double initial_step, double step_growth,
          bool barzilai_borwein)
      : c1_(c1),
        beta_(beta),
        step_growth_(step_growth),
        alpha_(initial_step),
        bb_(barzilai_borwein) {}

  al::InnerResult Minimize(al::Subproblem& phi_fn, Eigen::VectorXd* z,
                           double omega, int max_iterations,
                           const al::Deadline& deadline) override {
    al::InnerResult r;
    const int n = phi_fn.n();
    grad_.resize(n);
    trial_.resize(n);
    recent_.clear();
    double phi = 0.0;
    EvalStatus s = phi_fn.Gradient(z->data(), &phi, grad_.data());
    if (s != EvalStatus::kOk) {
      r.stop = s == EvalStatus::kFatal ? al::InnerStop::kFatal
                                       : al::InnerStop::kEvalError;
      r.message = phi_fn.error();
      return r;
    }
    for (;;) {
      const double pg =
          al::ProjectedGradientNorm(*z, grad_, phi_fn.lower(), phi_fn.upper());
      if (al::InnerStops(pg <= omega, max_iterations, deadline, &r)) return r;
      // p = -grad phi: steepest descent.
      double alpha0 = alpha_ * step_growth_;
      double phi_ref = NAN;
      if (bb_) {
        // Barzilai and Borwein (1988): alpha = s^T s / s^T y from the last
        // step, with the nonmonotone Armijo test of Grippo et al. over the
        // last kMemory values (Raydan 1997; Birgin, Martinez and Raydan's
        // spectral projected gradient, 2000).
        if (r.iterations > 0) {
          const double sy = (*z - z_prev_).dot(grad_ - grad_prev_);
          const double ss = (*z - z_prev_).squaredNorm();
          alpha0 = sy > 0 ? std::clamp(ss / sy, 1e-30, 1e30) : alpha_;
        }
        recent_.push_back(phi);
        if (recent_.size() > kMemory) recent_.erase(recent_.begin());
        phi_ref = *std::max_element(recent_.begin(), recent_.end());
        z_prev_ = *z;
        grad_prev_ = grad_;
      }
      al::LineSearchResult ls = al::ProjectedArmijo(
          phi_fn, -grad_, grad_, alpha0, c1_, beta_, z, &phi, &trial_, phi_ref);
      if (ls.stop != al::InnerStop::kConverged) {
        r.stop = ls.stop;
        r.message = phi_fn.error();
        return r;
      }
      alpha_ = ls.alpha;
      ++r.iterations;
      s = phi_fn.Gradient(z->data(), &phi, grad_.data());
      if (s != EvalStatus::kOk) {
        r.stop = s == EvalStatus::kFatal ? al::InnerStop::kFatal
                                         : al::InnerStop::kEvalError;
        r.message = phi_fn.error();
        return r;
      }
    }
  }

 private:
  static constexpr size_t kMemory = 10;
  double c1_, beta_, step_growth_;
  // The last accepted step; the next search starts at step_growth times it.
  double alpha_;
  bool bb_;
  Eigen::VectorXd grad_, trial_, z_prev_, grad_prev_;
  std::vector<double> recent_;
};

class GradientDescent final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "gradient-descent";
    m.version = "1.1";
    m.description =
        "steepest descent with Armijo backtracking; bounds by projection, "
        "constraints by an augmented Lagrangian (method of multipliers)";
    m.capabilities = 0;  // First derivatives only.
    m.options = al::Options::Specs(100000);
    m.options.push_back({.name = "initial_step",
                         .type = OptionType::kDouble,
                         .default_value = "1",
                         .description = "the first line search's trial step",
                         .minimum = 0,
                         .minimum_open = true});
    m.options.push_back({"step_rule",
                         OptionType::kString,
                         "backtracking",
                         "backtracking: steepest descent (Armijo from a "
                         "trial step that grows by step_growth); "
                         "barzilai-borwein: BB trial steps with a "
                         "nonmonotone Armijo test (spectral gradient)",
                         {"backtracking", "barzilai-borwein"}});
    m.options.push_back({.name = "step_growth",
                         .type = OptionType::kDouble,
                         .default_value = "2",
                         .description = "each later search starts at this "
                                        "times the last accepted step (1: "
                                        "never grow)",
                         .minimum = 1});
    return m;
  }

  explicit GradientDescent(const Options& options)
      : options_(options), al_(al::Options::From(options)) {}

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override {
    for (const auto& [k, v] : options_.values()) {
      result->settings.emplace_back(k, v);
    }
    Descent descent(
        options_.GetDouble("armijo_c1"),
        options_.GetDouble("backtracking_factor"),
        options_.GetDouble("initial_step") / options_.GetDouble("step_growth"),
        options_.GetDouble("step_growth"),
        options_.GetString("step_rule") == "barzilai-borwein");
    al::Solve(nlp, settings, al_, descent, result);
  }

 private:
  Options options_;
  al::Options al_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::GradientDescent);
