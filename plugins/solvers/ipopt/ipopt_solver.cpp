// Ipopt (Waechter and Biegler 2006) as a trajbench solver: a thin TNLP
// adapter over the NLP contract, which was shaped after TNLP for this.
//
// Option precedence, lowest first: Ipopt's own defaults; the run's
// SolveSettings mapped onto Ipopt (tol, constr_viol_tol, max_iter,
// max_cpu_time); this plugin's declared options (print_level,
// hessian_approximation, linear_solver) with the defaults below; then any
// other Ipopt option given as --option ipopt.KEY=VALUE, checked against
// Ipopt's own registry of options. Every value set is returned in
// SolveResult::settings, so the run records exactly what Ipopt ran with
// beyond its built-in defaults.
#include <IpoptConfig.h>
// MUMPS_VERSION: the headers of the MUMPS that Debian builds Ipopt with.
#include <dmumps_c.h>

#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpIpoptData.hpp>
#include <IpJournalist.hpp>
#include <IpTNLP.hpp>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#include <vector>

#include "trajbench/numbers.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

using Ipopt::Index;
using Ipopt::Number;

// Ipopt treats bounds beyond +-1e19 as infinite (nlp_*_bound_inf).
constexpr double kIpoptInfinity = 2e19;

double ToIpopt(double bound) {
  if (bound == kInfinity) return kIpoptInfinity;
  if (bound == -kInfinity) return -kIpoptInfinity;
  return bound;
}

class Adapter final : public Ipopt::TNLP {
 public:
  Adapter(Nlp& nlp, SolveResult* result)
      : nlp_(nlp), result_(result), dims_(nlp.dims()) {}

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = dims_.n;
    m = dims_.m;
    nnz_jac = dims_.nnz_jac;
    nnz_h = nlp_.has_hessian() ? dims_.nnz_hess : 0;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* zl, Number* zu, Index m, Number* gl,
                       Number* gu) override {
    nlp_.Bounds(zl, zu, gl, gu);
    for (Index i = 0; i < n; ++i) {
      zl[i] = ToIpopt(zl[i]);
      zu[i] = ToIpopt(zu[i]);
    }
    for (Index i = 0; i < m; ++i) {
      gl[i] = ToIpopt(gl[i]);
      gu[i] = ToIpopt(gu[i]);
    }
    return true;
  }

  // Ipopt asks for multipliers when warm_start_init_point is set: the
  // NLP's (Nlp::InitialMultipliers), or zeros if it has none (Ipopt then
  // pushes the bound multipliers off zero, warm_start_mult_bound_push).
  bool get_starting_point(Index n, bool init_x, Number* x, bool init_z,
                          Number* z_l, Number* z_u, Index m, bool init_lambda,
                          Number* lambda) override {
    if (init_x) nlp_.InitialPoint(x);
    if (!init_z && !init_lambda) return true;
    Multipliers start;
    const bool has = nlp_.InitialMultipliers(&start) &&
                     static_cast<Index>(start.lower.size()) == n &&
                     static_cast<Index>(start.upper.size()) == n &&
                     static_cast<Index>(start.constraints.size()) == m;
    if (init_z) {
      for (Index j = 0; j < n; ++j) {
        z_l[j] = has ? start.lower[j] : 0.0;
        z_u[j] = has ? start.upper[j] : 0.0;
      }
    }
    if (init_lambda) {
      for (Index i = 0; i < m; ++i)
        lambda[i] = has ? start.constraints[i] : 0.0;
    }
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& f) override {
    return Check(nlp_.EvalF(x, &f));
  }
  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    return Check(nlp_.EvalGradF(x, g));
  }
  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    return Check(nlp_.EvalG(x, g));
  }
  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* rows,
                  Index* cols, Number* values) override {
    if (values == nullptr) {
      nlp_.JacobianStructure(rows, cols);
      return true;
    }
    return Check(nlp_.EvalJacobian(x, values));
  }
  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index,
              const Number* lambda, bool, Index, Index* rows, Index* cols,
              Number* values) override {
    if (values == nullptr) {
      nlp_.HessianStructure(rows, cols);
      return true;
    }
    return Check(nlp_.EvalHessian(x, obj_factor, lambda, values));
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Index iter, Number obj,
                             Number inf_pr, Number inf_du, Number mu, Number,
                             Number regularization, Number alpha_du,
                             Number alpha_pr, Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    result_->history.push_back(
        {iter, obj, inf_pr, inf_du, mu, alpha_pr, alpha_du, regularization});
    result_->iterations = iter;
    // A fatal evaluation (an exception inside a plugin) stops the solve.
    return !fatal_;
  }

  void finalize_solution(Ipopt::SolverReturn, Index n, const Number* x,
                         const Number* z_l, const Number* z_u, Index m,
                         const Number*, const Number* lambda, Number obj,
                         const Ipopt::IpoptData* data,
                         Ipopt::IpoptCalculatedQuantities*) override {
    result_->z.assign(x, x + n);
    // Ipopt's convention is kkt.h's: grad f + J^T lambda - z_L + z_U = 0.
    result_->multipliers.constraints.assign(lambda, lambda + m);
    result_->multipliers.lower.assign(z_l, z_l + n);
    result_->multipliers.upper.assign(z_u, z_u + n);
    result_->objective = obj;
    if (data != nullptr) result_->iterations = data->iter_count();
  }

  bool fatal() const { return fatal_; }
  bool had_eval_error() const { return eval_errors_ > 0; }
  const std::string& eval_message() const { return message_; }

 private:
  // Evaluation errors go to Ipopt as such (false), so that it cuts the step.
  bool Check(EvalStatus s) {
    if (s == EvalStatus::kOk) return true;
    message_ = nlp_.last_error();
    if (s == EvalStatus::kFatal) fatal_ = true;
    ++eval_errors_;
    return false;
  }

  Nlp& nlp_;
  SolveResult* result_;
  NlpDims dims_;
  bool fatal_ = false;
  long eval_errors_ = 0;
  std::string message_;
};

// Ipopt reports a linear solver that cannot allocate its workspace (MUMPS
// INFO(1) = -13) only in its journal, at J_ERROR, and then treats the step
// computation as failed: the run ends Restoration_Failed or
// Error_In_Step_Computation, which would read as divergence. This journal
// keeps the linear-algebra errors so that the plugin can name the failed
// allocation; it prints nothing.
class LinearAlgebraErrors final : public Ipopt::Journal {
 public:
  LinearAlgebraErrors() : Journal("trajbench-linear-algebra", Ipopt::J_NONE) {
    SetPrintLevel(Ipopt::J_LINEAR_ALGEBRA, Ipopt::J_ERROR);
  }
  // The first line that reports exhausted memory; empty if none.
  std::string OutOfMemory() const {
    size_t at = text_.find("out of memory");
    if (at == std::string::npos) return "";
    size_t begin = text_.rfind('\n', at);
    begin = begin == std::string::npos ? 0 : begin + 1;
    return text_.substr(begin, text_.find('\n', at) - begin);
  }

 protected:
  void PrintImpl(Ipopt::EJournalCategory, Ipopt::EJournalLevel,
                 const char* str) override {
    if (text_.size() < 4096) text_ += str;
  }
  void PrintfImpl(Ipopt::EJournalCategory category, Ipopt::EJournalLevel level,
                  const char* format, va_list ap) override {
    char buf[1024];
    std::vsnprintf(buf, sizeof buf, format, ap);
    PrintImpl(category, level, buf);
  }
  void FlushBufferImpl() override {}

 private:
  std::string text_;
};

SolveStatus MapStatus(Ipopt::ApplicationReturnStatus s) {
  using A = Ipopt::ApplicationReturnStatus;
  switch (s) {
    case A::Solve_Succeeded:
      return SolveStatus::kSolved;
    case A::Solved_To_Acceptable_Level:
    case A::Feasible_Point_Found:
      return SolveStatus::kAcceptable;
    case A::Infeasible_Problem_Detected:
      return SolveStatus::kInfeasible;
    case A::Maximum_Iterations_Exceeded:
      return SolveStatus::kIterationLimit;
    case A::Maximum_CpuTime_Exceeded:
      return SolveStatus::kTimeLimit;
    case A::Diverging_Iterates:
    case A::Search_Direction_Becomes_Too_Small:
    case A::Restoration_Failed:
    case A::Error_In_Step_Computation:
      return SolveStatus::kDiverged;
    case A::Invalid_Number_Detected:
      return SolveStatus::kEvalError;
    case A::Insufficient_Memory:
      return SolveStatus::kOutOfMemory;
    default:
      return SolveStatus::kError;
  }
}

std::string StatusText(Ipopt::ApplicationReturnStatus s) {
  using A = Ipopt::ApplicationReturnStatus;
  switch (s) {
    case A::Solve_Succeeded:
      return "Solve_Succeeded";
    case A::Solved_To_Acceptable_Level:
      return "Solved_To_Acceptable_Level";
    case A::Infeasible_Problem_Detected:
      return "Infeasible_Problem_Detected";
    case A::Search_Direction_Becomes_Too_Small:
      return "Search_Direction_Becomes_Too_Small";
    case A::Diverging_Iterates:
      return "Diverging_Iterates";
    case A::User_Requested_Stop:
      return "User_Requested_Stop";
    case A::Feasible_Point_Found:
      return "Feasible_Point_Found";
    case A::Maximum_Iterations_Exceeded:
      return "Maximum_Iterations_Exceeded";
    case A::Restoration_Failed:
      return "Restoration_Failed";
    case A::Error_In_Step_Computation:
      return "Error_In_Step_Computation";
    case A::Maximum_CpuTime_Exceeded:
      return "Maximum_CpuTime_Exceeded";
    case A::Not_Enough_Degrees_Of_Freedom:
      return "Not_Enough_Degrees_Of_Freedom";
    case A::Invalid_Problem_Definition:
      return "Invalid_Problem_Definition";
    case A::Invalid_Option:
      return "Invalid_Option";
    case A::Invalid_Number_Detected:
      return "Invalid_Number_Detected";
    case A::Unrecoverable_Exception:
      return "Unrecoverable_Exception";
    case A::NonIpopt_Exception_Thrown:
      return "NonIpopt_Exception_Thrown";
    case A::Insufficient_Memory:
      return "Insufficient_Memory";
    case A::Internal_Error:
      return "Internal_Error";
  }
  return "unknown";
}

Ipopt::SmartPtr<Ipopt::IpoptApplication> NewApplication() {
  // No console output of its own: print_level decides, and the journal
  // prints to stdout only when asked.
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetStringValue("sb", "yes");
  return app;
}

// Checks an Ipopt option against Ipopt's own registry (that of an
// application): name, type, range.
std::string CheckIpoptOption(Ipopt::RegisteredOptions& registry,
                             const std::string& key, const std::string& value) {
  Ipopt::SmartPtr<const Ipopt::RegisteredOption> opt = registry.GetOption(key);
  if (!Ipopt::IsValid(opt)) return "unknown Ipopt option '" + key + "'";
  switch (opt->Type()) {
    case Ipopt::OT_Number: {
      const std::optional<double> v = ParseReal(value);
      if (!v) {
        return "malformed value '" + value + "' for Ipopt option '" + key +
               "': expected a number";
      }
      if (!opt->IsValidNumberSetting(*v)) {
        return "value " + value + " out of range for Ipopt option '" + key +
               "'";
      }
      return "";
    }
    case Ipopt::OT_Integer: {
      const std::optional<int> v = ParseInt(value);
      if (!v) {
        return "malformed value '" + value + "' for Ipopt option '" + key +
               "': expected an integer";
      }
      if (!opt->IsValidIntegerSetting(*v)) {
        return "value " + value + " out of range for Ipopt option '" + key +
               "'";
      }
      return "";
    }
    case Ipopt::OT_String:
      if (!opt->IsValidStringSetting(value)) {
        return "invalid value '" + value + "' for Ipopt option '" + key + "'";
      }
      return "";
    default:
      return "Ipopt option '" + key + "' has an unknown type";
  }
}

// The validator of extra options (PluginMeta::validate_extra_option), which
// the host calls before a run: the registry of a fresh application.
std::string ValidateIpoptOption(const std::string& key,
                                const std::string& value) {
  return CheckIpoptOption(*NewApplication()->RegOptions(), key, value);
}

class IpoptSolver final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "ipopt";
    m.version = "1.0";
    m.backend_version =
        std::string("Ipopt ") + IPOPT_VERSION + ", MUMPS " + MUMPS_VERSION;
    m.description =
        "interior-point NLP solver (COIN-OR Ipopt), sparse, exact or "
        "limited-memory Hessian";
    m.capabilities = 0;  // Sparse; works with or without a Hessian.
    constexpr double kInf = std::numeric_limits<double>::infinity();
    m.options = {
        {"print_level",
         OptionType::kInt,
         "0",
         "Ipopt's output verbosity (0-12)",
         {}},
        {"hessian_approximation",
         OptionType::kString,
         "exact",
         "exact (the NLP's Hessian) or limited-memory (L-BFGS)",
         {"exact", "limited-memory"}},
        {"linear_solver",
         OptionType::kString,
         "mumps",
         "sparse symmetric indefinite solver (Debian's Ipopt has MUMPS)",
         {}},
        // Not Ipopt's own: how to start where the NLP brings multipliers.
        {"warm_start",
         OptionType::kString,
         "multipliers",
         "where the NLP has multipliers to start from (a refinement's later "
         "pass): multipliers (Ipopt's warm_start_init_point with them, "
         "mu_init = warm_start_mu, both warm-start pushes = "
         "warm_start_push) or none (the point only)",
         {"multipliers", "none"}},
        {"warm_start_mu",
         OptionType::kDouble,
         "1e-6",
         "mu_init of a warm start (the README's mesh refinement section "
         "has the measurements)",
         {},
         0.0,
         kInf,
         true},
        {"warm_start_push",
         OptionType::kDouble,
         "1e-6",
         "warm_start_bound_push and warm_start_mult_bound_push of a warm "
         "start",
         {},
         0.0,
         kInf,
         true},
    };
    m.validate_extra_option = &ValidateIpoptOption;
    return m;
  }

  explicit IpoptSolver(const Options& options) : options_(options) {}

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override {
    auto app = NewApplication();
    auto& settings_out = result->settings;
    // Every option is checked against this application's registry: one
    // application per solve, where a fresh one per option made seven.
    auto set = [&](const std::string& key, const std::string& value) {
      std::string why = CheckIpoptOption(*app->RegOptions(), key, value);
      if (!why.empty()) throw OptionError(why);
      auto opt = app->RegOptions()->GetOption(key);
      bool ok = false;
      if (opt->Type() == Ipopt::OT_Number) {
        ok = app->Options()->SetNumericValue(key, *ParseReal(value));
      } else if (opt->Type() == Ipopt::OT_Integer) {
        ok = app->Options()->SetIntegerValue(key, *ParseInt(value));
      } else {
        ok = app->Options()->SetStringValue(key, value);
      }
      if (!ok) throw OptionError("Ipopt rejected option " + key + "=" + value);
      for (auto& kv : settings_out) {
        if (kv.first == key) {
          kv.second = value;
          return;
        }
      }
      settings_out.emplace_back(key, value);
    };
    auto num = [](double v) {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.17g", v);
      return std::string(buf);
    };
    set("tol", num(settings.optimality_tolerance));
    set("constr_viol_tol", num(settings.feasibility_tolerance));
    set("max_iter", std::to_string(settings.max_iterations));
    if (settings.max_wall_time > 0) {
      // Ipopt 3.11 limits CPU time only; the harness enforces wall time.
      set("max_cpu_time", num(settings.max_wall_time));
    }
    for (const auto& [k, v] : options_.values()) {
      if (!k.starts_with("warm_start")) set(k, v);
    }
    Multipliers start;
    if (options_.GetString("warm_start") == "multipliers" &&
        nlp.InitialMultipliers(&start)) {
      set("warm_start_init_point", "yes");
      set("mu_init", num(options_.GetDouble("warm_start_mu")));
      set("warm_start_bound_push", num(options_.GetDouble("warm_start_push")));
      set("warm_start_mult_bound_push",
          num(options_.GetDouble("warm_start_push")));
    }
    if (!nlp.has_hessian() &&
        options_.GetString("hessian_approximation") == "exact") {
      set("hessian_approximation", "limited-memory");
    }
    for (const auto& [k, v] : options_.extras()) set(k, v);

    Ipopt::ApplicationReturnStatus status = app->Initialize();
    if (status != Ipopt::Solve_Succeeded) {
      result->status = SolveStatus::kError;
      result->native_code = static_cast<int>(status);
      result->native_message =
          "Ipopt failed to initialize: " + StatusText(status);
      return;
    }
    Ipopt::SmartPtr<LinearAlgebraErrors> errors = new LinearAlgebraErrors;
    app->Jnlst()->AddJournal(GetRawPtr(errors));
    Ipopt::SmartPtr<Adapter> adapter = new Adapter(nlp, result);
    status =
        app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(adapter)));
    result->native_code = static_cast<int>(status);
    result->native_message = StatusText(status);
    result->status = MapStatus(status);
    const std::string out_of_memory = errors->OutOfMemory();
    if (!out_of_memory.empty() && result->status != SolveStatus::kSolved &&
        result->status != SolveStatus::kAcceptable) {
      result->status = SolveStatus::kOutOfMemory;
      result->native_message += ": " + out_of_memory;
    } else if (adapter->fatal()) {
      result->status = SolveStatus::kError;
      result->native_message += ": " + adapter->eval_message();
    } else if (adapter->had_eval_error() &&
               result->status != SolveStatus::kSolved &&
               result->status != SolveStatus::kAcceptable &&
               result->status != SolveStatus::kIterationLimit &&
               result->status != SolveStatus::kTimeLimit) {
      result->status = SolveStatus::kEvalError;
      result->native_message +=
          ": last evaluation error: " + adapter->eval_message();
    }
  }

 private:
  Options options_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::IpoptSolver);
