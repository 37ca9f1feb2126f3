// NLopt (S. G. Johnson, https://github.com/stevengj/nlopt) as a trajbench
// solver, through its C API, any algorithm by name
// (--option nlopt.algorithm=LD_SLSQP).
//
// The dense adapter: NLopt's vector constraints take dense m x n Jacobians
// (row-major), so the NLP's sparse triplets are scattered into a dense
// array on each evaluation (duplicates summed). Hence the size limit
// (PluginMeta::max_variables, kNeedsDenseDerivatives): beyond it the host
// records the run as skipped. g_l <= g <= g_u becomes one equality
// mconstraint  g_i - g_l_i = 0  for each row with g_l_i == g_u_i, and one
// inequality mconstraint with  g_i - g_u_i <= 0  for each finite upper side
// and  g_l_i - g_i <= 0  for each finite lower side of the other rows. g
// and its Jacobian are evaluated once per point and shared by both.
//
// Tolerances (SolveSettings -> NLopt), exactly:
//   per-constraint tol (every row of both mconstraints) = feasibility_tolerance
//   ftol_rel = optimality_tolerance and xtol_rel = optimality_tolerance,
//              unless the options ftol_rel / xtol_rel are set (>= 0)
//   ftol_abs = the option ftol_abs (default 0: off)
//   maxeval  = max_iterations (NLopt limits evaluations of f, not
//              iterations), unless the option maxeval is set (> 0)
//   maxtime  = max_wall_time, if positive
// and the same ftol/xtol on the local optimizer of AUGLAG and MLSL. NLopt's
// convergence tests are on the change of f and z, not on a KKT measure, so
// after a successful return the plugin measures the constraint violation
// itself: solved if it is at most feasibility_tolerance, acceptable if at
// most acceptable_tolerance, else infeasible (NLopt stopped moving at an
// infeasible point). SolveResult::iterations counts objective evaluations.
//
// No exception and no evaluation failure passes through NLopt's C code:
// each callback catches everything, records it and calls nlopt_force_stop;
// after nlopt_optimize returns the recorded failure becomes the status
// (EvalStatus::kEvalError -> eval_error, kFatal or an exception -> error),
// as pagmo2 does at its NLopt boundary.
#include <nlopt.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "trajbench/plugin.h"

namespace trajbench {
namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

std::vector<std::string> AlgorithmNames() {
  std::vector<std::string> names;
  for (int a = 0; a < NLOPT_NUM_ALGORITHMS; ++a) {
    const char* s = nlopt_algorithm_to_string(static_cast<nlopt_algorithm>(a));
    if (s != nullptr) names.emplace_back(s);
  }
  return names;
}

std::string Version() {
  int major = 0, minor = 0, bugfix = 0;
  nlopt_version(&major, &minor, &bugfix);
  return "NLopt " + std::to_string(major) + "." + std::to_string(minor) + "." +
         std::to_string(bugfix);
}

// What an algorithm handles, from the NLopt manual ("NLopt Algorithms").
struct Support {
  bool equality = false;
  bool inequality = false;
  bool needs_local = false;  // AUGLAG, MLSL: a subsidiary optimizer.
  bool global = false;       // Needs finite bounds on every variable.
  bool derivatives = false;  // Uses gradients (LD_, GD_).
};

Support SupportOf(const std::string& name) {
  Support s;
  auto is = [&](std::initializer_list<const char*> names) {
    for (const char* n : names) {
      if (name == n) return true;
    }
    return false;
  };
  s.equality =
      is({"LD_SLSQP", "LN_COBYLA", "LD_AUGLAG", "LN_AUGLAG", "LD_AUGLAG_EQ",
          "LN_AUGLAG_EQ", "AUGLAG", "AUGLAG_EQ", "GN_ISRES"});
  s.inequality =
      is({"LD_SLSQP", "LN_COBYLA", "LD_MMA", "LD_CCSAQ", "LD_AUGLAG",
          "LN_AUGLAG", "LD_AUGLAG_EQ", "LN_AUGLAG_EQ", "AUGLAG", "AUGLAG_EQ",
          "GN_ISRES", "GN_ORIG_DIRECT", "GN_ORIG_DIRECT_L", "GN_AGS"});
  s.needs_local = is({"AUGLAG", "AUGLAG_EQ", "LD_AUGLAG", "LN_AUGLAG",
                      "LD_AUGLAG_EQ", "LN_AUGLAG_EQ", "G_MLSL", "G_MLSL_LDS",
                      "GN_MLSL", "GD_MLSL", "GN_MLSL_LDS", "GD_MLSL_LDS"});
  s.global = name.rfind("G", 0) == 0;
  s.derivatives = name.rfind("LD_", 0) == 0 || name.rfind("GD_", 0) == 0;
  return s;
}

// The NLP behind NLopt's callbacks, with the dense adapter.
class Adapter {
 public:
  explicit Adapter(Nlp& nlp) : nlp_(nlp), dims_(nlp.dims()) {
    const int n = dims_.n, m = dims_.m;
    z_l_.resize(n);
    z_u_.resize(n);
    g_l_.resize(m);
    g_u_.resize(m);
    nlp_.Bounds(z_l_.data(), z_u_.data(), g_l_.data(), g_u_.data());
    for (int i = 0; i < m; ++i) {
      if (g_l_[i] == g_u_[i]) {
        eq_.push_back(i);
      } else {
        if (std::isfinite(g_u_[i])) ineq_.push_back({i, 1.0});
        if (std::isfinite(g_l_[i])) ineq_.push_back({i, -1.0});
      }
    }
    rows_.resize(dims_.nnz_jac);
    cols_.resize(dims_.nnz_jac);
    nlp_.JacobianStructure(rows_.data(), cols_.data());
    jac_.resize(dims_.nnz_jac);
    g_.resize(m);
    at_.assign(n, NAN);
    // Where each row of g goes in the stacked constraints (-1: nowhere).
    eq_index_.assign(m, -1);
    for (size_t k = 0; k < eq_.size(); ++k) eq_index_[eq_[k]] = int(k);
  }

  const std::vector<double>& lower() const { return z_l_; }
  const std::vector<double>& upper() const { return z_u_; }
  int num_eq() const { return static_cast<int>(eq_.size()); }
  int num_ineq() const { return static_cast<int>(ineq_.size()); }
  void set_opt(nlopt_opt opt) { opt_ = opt; }
  EvalStatus failure() const { return failure_; }
  const std::string& message() const { return message_; }
  std::vector<IterationRecord>* history() { return &history_; }

  static double Objective(unsigned n, const double* x, double* grad,
                          void* data) {
    auto* self = static_cast<Adapter*>(data);
    try {
      double f = 0.0;
      if (!self->Ok(self->nlp_.EvalF(x, &f), "f")) return HUGE_VAL;
      if (grad != nullptr &&
          !self->Ok(self->nlp_.EvalGradF(x, grad), "grad f")) {
        std::fill(grad, grad + n, 0.0);
        return HUGE_VAL;
      }
      const bool same =
          std::equal(x, x + n, self->at_.begin()) && self->g_valid_;
      self->history_.push_back({static_cast<int>(self->history_.size()), f,
                                same ? self->Violation() : NAN, NAN, 0.0, 0.0,
                                0.0});
      return f;
    } catch (const std::exception& e) {
      self->Fail(EvalStatus::kFatal, std::string("exception: ") + e.what());
    } catch (...) {
      self->Fail(EvalStatus::kFatal, "unknown exception");
    }
    return HUGE_VAL;
  }

  // c_k = g_i - g_l_i for the equality rows.
  static void Equality(unsigned mc, double* result, unsigned n, const double* x,
                       double* grad, void* data) {
    auto* self = static_cast<Adapter*>(data);
    self->Constraints(mc, result, n, x, grad, /*equality=*/true);
  }
  // c_k = s (g_i - side) for the inequality sides.
  static void Inequality(unsigned mc, double* result, unsigned n,
                         const double* x, double* grad, void* data) {
    auto* self = static_cast<Adapter*>(data);
    self->Constraints(mc, result, n, x, grad, /*equality=*/false);
  }

  // Largest violation of bounds and constraints at z (evaluates g).
  double MeasureViolation(const double* z) {
    double v = 0.0;
    for (int j = 0; j < dims_.n; ++j) {
      v = std::max({v, z_l_[j] - z[j], z[j] - z_u_[j]});
    }
    if (dims_.m == 0) return v;
    if (nlp_.EvalG(z, g_.data()) != EvalStatus::kOk) return NAN;
    return std::max(v, Violation());
  }

  // The scaled dual infeasibility at z, since NLopt returns no multipliers:
  // the SDK's KKT residuals with least-squares multipliers over the set
  // active within `active_tol` (kkt.h), the measure the harness applies to
  // every run. NaN if z cannot be evaluated.
  double EstimateDual(const double* z, double active_tol) {
    return trajbench::ComputeKkt(nlp_, z, nullptr, active_tol).stationarity;
  }

 private:
  double Violation() const {
    double v = 0.0;
    for (int i = 0; i < dims_.m; ++i) {
      v = std::max({v, g_l_[i] - g_[i], g_[i] - g_u_[i]});
    }
    return v;
  }

  bool Ok(EvalStatus s, const char* what) {
    if (s == EvalStatus::kOk) return true;
    Fail(s, std::string(what) + ": " + nlp_.last_error());
    return false;
  }

  void Fail(EvalStatus s, const std::string& message) {
    // The first failure is the one reported.
    if (failure_ == EvalStatus::kOk) {
      failure_ = s;
      message_ = message;
    }
    if (opt_ != nullptr) nlopt_force_stop(opt_);
  }

  // g (and its Jacobian if wanted) at x, evaluated once per point.
  bool Evaluate(const double* x, bool want_jacobian) {
    const int n = dims_.n;
    if (!std::equal(x, x + n, at_.begin())) {
      std::copy(x, x + n, at_.begin());
      g_valid_ = jac_valid_ = false;
    }
    if (!g_valid_) {
      if (!Ok(nlp_.EvalG(x, g_.data()), "g")) return false;
      g_valid_ = true;
    }
    if (want_jacobian && !jac_valid_) {
      if (!Ok(nlp_.EvalJacobian(x, jac_.data()), "Jacobian")) return false;
      jac_valid_ = true;
    }
    return true;
  }

  void Constraints(unsigned mc, double* result, unsigned n, const double* x,
                   double* grad, bool equality) {
    try {
      if (!Evaluate(x, grad != nullptr)) {
        std::fill(result, result + mc, HUGE_VAL);
        if (grad != nullptr) std::fill(grad, grad + size_t(mc) * n, 0.0);
        return;
      }
      if (equality) {
        for (unsigned k = 0; k < mc; ++k) {
          result[k] = g_[eq_[k]] - g_l_[eq_[k]];
        }
      } else {
        for (unsigned k = 0; k < mc; ++k) {
          const auto [i, s] = ineq_[k];
          result[k] = s > 0 ? g_[i] - g_u_[i] : g_l_[i] - g_[i];
        }
      }
      if (grad == nullptr) return;
      // The dense adapter: scatter the sparse rows into NLopt's row-major
      // mc x n array.
      std::fill(grad, grad + size_t(mc) * n, 0.0);
      if (equality) {
        for (int k = 0; k < dims_.nnz_jac; ++k) {
          const int row = eq_index_[rows_[k]];
          if (row >= 0) grad[size_t(row) * n + cols_[k]] += jac_[k];
        }
      } else {
        // An inequality row may appear twice (both sides): build a map once.
        if (ineq_rows_of_.empty()) {
          ineq_rows_of_.resize(dims_.m);
          for (size_t k = 0; k < ineq_.size(); ++k) {
            ineq_rows_of_[ineq_[k].first].push_back(int(k));
          }
        }
        for (int k = 0; k < dims_.nnz_jac; ++k) {
          for (int row : ineq_rows_of_[rows_[k]]) {
            grad[size_t(row) * n + cols_[k]] += ineq_[row].second * jac_[k];
          }
        }
      }
    } catch (const std::exception& e) {
      Fail(EvalStatus::kFatal, std::string("exception: ") + e.what());
    } catch (...) {
      Fail(EvalStatus::kFatal, "unknown exception");
    }
  }

  Nlp& nlp_;
  NlpDims dims_;
  nlopt_opt opt_ = nullptr;
  std::vector<double> z_l_, z_u_, g_l_, g_u_;
  std::vector<int> eq_, eq_index_;
  std::vector<std::pair<int, double>> ineq_;
  std::vector<std::vector<int>> ineq_rows_of_;
  std::vector<int> rows_, cols_;
  std::vector<double> jac_, g_, at_;
  bool g_valid_ = false, jac_valid_ = false;
  EvalStatus failure_ = EvalStatus::kOk;
  std::string message_;
  std::vector<IterationRecord> history_;
};

// Owns an nlopt_opt.
struct OptDeleter {
  void operator()(nlopt_opt o) const { nlopt_destroy(o); }
};
using OptPtr = std::unique_ptr<std::remove_pointer_t<nlopt_opt>, OptDeleter>;

class NloptSolver final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "nlopt";
    m.version = "1.0";
    m.backend_version = Version();
    m.description =
        "NLopt, any algorithm by name (SLSQP, MMA, CCSAQ, AUGLAG, COBYLA, "
        "L-BFGS, ...), through a dense adapter";
    m.capabilities = kNeedsDenseDerivatives;
    // Dense m x n Jacobians, and SLSQP's O((n+m)^2) workspace and O(n^3)
    // work per iteration: beyond 2000 variables a run takes minutes per
    // iteration and gigabytes.
    m.max_variables = kMaxVariables;
    const std::vector<std::string> names = AlgorithmNames();
    m.options = {
        {"algorithm", OptionType::kString, "LD_SLSQP",
         "the NLopt algorithm, by its NLopt name", names},
        {"local_algorithm", OptionType::kString, "LD_LBFGS",
         "the subsidiary optimizer of AUGLAG and MLSL", names},
        {"ftol_rel",
         OptionType::kDouble,
         "-1",
         "relative change of f to stop; < 0: "
         "SolveSettings::optimality_tolerance",
         {}},
        {"xtol_rel",
         OptionType::kDouble,
         "-1",
         "relative change of z to stop; < 0: "
         "SolveSettings::optimality_tolerance",
         {}},
        {"ftol_abs",
         OptionType::kDouble,
         "0",
         "absolute change of f to stop; 0: off",
         {}},
        {"maxeval",
         OptionType::kInt,
         "0",
         "evaluations of f; 0: SolveSettings::max_iterations",
         {}},
        {"acceptable_tolerance",
         OptionType::kDouble,
         "1e-6",
         "a converged point violating the constraints by at most this "
         "(but more than feasibility_tolerance) is acceptable",
         {}},
    };
    return m;
  }

  explicit NloptSolver(const Options& options) : options_(options) {
    const Support local = SupportOf(options.GetString("local_algorithm"));
    if (local.global || local.needs_local) {
      throw OptionError("local_algorithm '" +
                        options.GetString("local_algorithm") +
                        "' is not a local NLopt algorithm");
    }
  }

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override {
    const std::string name = options_.GetString("algorithm");
    const std::string local_name = options_.GetString("local_algorithm");
    const Support sup = SupportOf(name);
    const nlopt_algorithm alg = nlopt_algorithm_from_string(name.c_str());
    auto& rec = result->settings;
    for (const auto& [k, v] : options_.values()) rec.emplace_back(k, v);

    const NlpDims dims = nlp.dims();
    Adapter adapter(nlp);
    auto skip = [&](const std::string& why) {
      result->status = SolveStatus::kSkipped;
      result->native_message = "NLopt " + name + " " + why;
    };
    if (dims.n > kMaxVariables) {
      return skip("(dense adapter) accepts at most " +
                  std::to_string(kMaxVariables) + " variables; this NLP has " +
                  std::to_string(dims.n));
    }
    if (adapter.num_eq() > 0 && !sup.equality) {
      return skip("does not support equality constraints (this NLP has " +
                  std::to_string(adapter.num_eq()) + ")");
    }
    if (adapter.num_ineq() > 0 && !sup.inequality) {
      return skip("does not support inequality constraints (this NLP has " +
                  std::to_string(adapter.num_ineq()) + ")");
    }
    if (sup.global) {
      for (int j = 0; j < dims.n; ++j) {
        if (!std::isfinite(adapter.lower()[j]) ||
            !std::isfinite(adapter.upper()[j])) {
          return skip(
              "is a global algorithm and needs finite bounds on "
              "every variable");
        }
      }
    }

    OptPtr opt(nlopt_create(alg, static_cast<unsigned>(dims.n)));
    if (!opt) throw std::runtime_error("nlopt_create failed for " + name);
    adapter.set_opt(opt.get());
    auto check = [&](nlopt_result r, const char* what) {
      if (r < 0) {
        const char* msg = nlopt_get_errmsg(opt.get());
        throw std::runtime_error(std::string("NLopt ") + what +
                                 " failed: " + nlopt_result_to_string(r) +
                                 (msg ? std::string(": ") + msg : ""));
      }
    };
    const double ftol_rel = options_.GetDouble("ftol_rel") >= 0
                                ? options_.GetDouble("ftol_rel")
                                : settings.optimality_tolerance;
    const double xtol_rel = options_.GetDouble("xtol_rel") >= 0
                                ? options_.GetDouble("xtol_rel")
                                : settings.optimality_tolerance;
    const double ftol_abs = options_.GetDouble("ftol_abs");
    const int maxeval = options_.GetInt("maxeval") > 0
                            ? options_.GetInt("maxeval")
                            : settings.max_iterations;
    const double tol = settings.feasibility_tolerance;

    check(nlopt_set_lower_bounds(opt.get(), adapter.lower().data()),
          "set_lower_bounds");
    check(nlopt_set_upper_bounds(opt.get(), adapter.upper().data()),
          "set_upper_bounds");
    check(nlopt_set_min_objective(opt.get(), &Adapter::Objective, &adapter),
          "set_min_objective");
    if (adapter.num_eq() > 0) {
      std::vector<double> tols(adapter.num_eq(), tol);
      check(nlopt_add_equality_mconstraint(opt.get(), adapter.num_eq(),
                                           &Adapter::Equality, &adapter,
                                           tols.data()),
            "add_equality_mconstraint");
    }
    if (adapter.num_ineq() > 0) {
      std::vector<double> tols(adapter.num_ineq(), tol);
      check(nlopt_add_inequality_mconstraint(opt.get(), adapter.num_ineq(),
                                             &Adapter::Inequality, &adapter,
                                             tols.data()),
            "add_inequality_mconstraint");
    }
    check(nlopt_set_ftol_rel(opt.get(), ftol_rel), "set_ftol_rel");
    check(nlopt_set_xtol_rel(opt.get(), xtol_rel), "set_xtol_rel");
    check(nlopt_set_ftol_abs(opt.get(), ftol_abs), "set_ftol_abs");
    check(nlopt_set_maxeval(opt.get(), maxeval), "set_maxeval");
    if (settings.max_wall_time > 0) {
      check(nlopt_set_maxtime(opt.get(), settings.max_wall_time),
            "set_maxtime");
    }
    OptPtr local;
    if (sup.needs_local) {
      local.reset(nlopt_create(nlopt_algorithm_from_string(local_name.c_str()),
                               static_cast<unsigned>(dims.n)));
      if (!local) throw std::runtime_error("nlopt_create failed");
      check(nlopt_set_ftol_rel(local.get(), ftol_rel), "local set_ftol_rel");
      check(nlopt_set_xtol_rel(local.get(), xtol_rel), "local set_xtol_rel");
      check(nlopt_set_ftol_abs(local.get(), ftol_abs), "local set_ftol_abs");
      check(nlopt_set_local_optimizer(opt.get(), local.get()),
            "set_local_optimizer");
    }
    rec.emplace_back("nlopt.algorithm", name);
    if (sup.needs_local) rec.emplace_back("nlopt.local_algorithm", local_name);
    rec.emplace_back("nlopt.ftol_rel", Num(ftol_rel));
    rec.emplace_back("nlopt.xtol_rel", Num(xtol_rel));
    rec.emplace_back("nlopt.ftol_abs", Num(ftol_abs));
    rec.emplace_back("nlopt.maxeval", std::to_string(maxeval));
    rec.emplace_back("nlopt.maxtime", Num(settings.max_wall_time));
    rec.emplace_back("nlopt.constraint_tol", Num(tol));
    rec.emplace_back("nlopt.equality_constraints",
                     std::to_string(adapter.num_eq()));
    rec.emplace_back("nlopt.inequality_constraints",
                     std::to_string(adapter.num_ineq()));
    rec.emplace_back("iterations_count", "objective evaluations");

    std::vector<double> z(dims.n);
    nlp.InitialPoint(z.data());
    // NLopt rejects a start outside the bounds; start at the nearest point.
    for (int j = 0; j < dims.n; ++j) {
      z[j] = std::clamp(z[j], adapter.lower()[j], adapter.upper()[j]);
    }
    double f = NAN;
    const nlopt_result r = nlopt_optimize(opt.get(), z.data(), &f);
    const char* errmsg = nlopt_get_errmsg(opt.get());

    result->native_code = static_cast<int>(r);
    result->native_message = std::string("NLOPT_") + nlopt_result_to_string(r);
    if (errmsg != nullptr && *errmsg != '\0') {
      result->native_message += std::string(": ") + errmsg;
    }
    result->z = z;
    result->objective = f;
    result->iterations = nlopt_get_numevals(opt.get());
    result->history = std::move(*adapter.history());

    if (adapter.failure() != EvalStatus::kOk) {
      result->status = adapter.failure() == EvalStatus::kEvalError
                           ? SolveStatus::kEvalError
                           : SolveStatus::kError;
      result->native_message +=
          " (stopped by trajbench: " + adapter.message() + ")";
      return;
    }
    const double violation = adapter.MeasureViolation(z.data());
    const double acceptable = options_.GetDouble("acceptable_tolerance");
    const double dual = adapter.EstimateDual(z.data(), acceptable);
    result->native_message += "; trajbench measures violation " +
                              Num(violation) + ", estimated dual " + Num(dual);
    // Solved only if the point meets the run's tolerances, measured here.
    const bool optimal = dual <= settings.optimality_tolerance;
    const bool feasible = violation <= tol;
    const bool nearly = violation <= acceptable;
    switch (r) {
      case NLOPT_SUCCESS:
      case NLOPT_STOPVAL_REACHED:
      case NLOPT_FTOL_REACHED:
      case NLOPT_XTOL_REACHED:
        // NLopt's tests are on the change of f and z: its convergence is
        // "acceptable" unless the KKT estimate confirms the tolerances.
        result->status = feasible && optimal ? SolveStatus::kSolved
                         : nearly            ? SolveStatus::kAcceptable
                                             : SolveStatus::kInfeasible;
        break;
      case NLOPT_ROUNDOFF_LIMITED:
      case NLOPT_FAILURE:
        // "The optimization still typically returns a useful result"
        // (NLopt manual, on ROUNDOFF_LIMITED); L-BFGS and SLSQP also return
        // FAILURE when their line search fails at a solution. Acceptable
        // if the point measures feasible and stationary; otherwise the
        // search failed (FAILURE: a singular or failed QP subproblem, or no
        // descent), or stopped at an infeasible point.
        if (feasible && optimal) {
          result->status = SolveStatus::kAcceptable;
        } else if (r == NLOPT_ROUNDOFF_LIMITED && !nearly) {
          result->status = SolveStatus::kInfeasible;
        } else {
          result->status = SolveStatus::kDiverged;
        }
        break;
      case NLOPT_MAXEVAL_REACHED:
        result->status = SolveStatus::kIterationLimit;
        break;
      case NLOPT_MAXTIME_REACHED:
        result->status = SolveStatus::kTimeLimit;
        break;
      case NLOPT_OUT_OF_MEMORY:
        result->status = SolveStatus::kOutOfMemory;
        break;
      case NLOPT_INVALID_ARGS:
      case NLOPT_FORCED_STOP:
      default:
        result->status = SolveStatus::kError;
        break;
    }
  }

 private:
  static constexpr int kMaxVariables = 2000;
  Options options_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::NloptSolver);
