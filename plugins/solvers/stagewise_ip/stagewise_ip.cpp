// stagewise-ip: a primal-dual interior point on the lines of Ipopt
// (Waechter and Biegler 2006, "On the implementation of an interior-point
// filter line-search algorithm for large-scale nonlinear programming",
// Math. Programming 106(1), 25-57; equation and section numbers below are
// theirs), whose Newton systems are factorized through the NLP's stage
// view (BlockKkt, ../common/block_kkt.h) instead of a general sparse LDL^T.
//
// The NLP  min f(x)  s.t.  g_l <= g(x) <= g_u,  x_l <= x <= x_u  becomes,
// with a slack s_r for every row whose bounds differ,
//   min f(x)  s.t.  c(x, s) = 0,  x_l <= x <= x_u,  g_l <= s <= g_u,
// c_E = g_E - g_l on the equality rows, c_I = g_I - s on the others. Every
// bound is relaxed by bound_relax_factor (sec. 3.5), which also turns a
// fixed variable into a narrow interval, as Ipopt's relax_bounds does.
//
// Per iteration: the barrier problem's Newton step (eq. 11-13), the slacks
// eliminated, so that the system is BlockKkt's K with D_w = Sigma_x +
// delta_w and D_c = delta_c on equality rows, 1 / (Sigma_s + delta_w) +
// delta_c on inequality rows; inertia correction (sec. 3.1, algorithm IC)
// until K has n positive and m negative eigenvalues; the fraction to the
// boundary (eq. 15-16); the filter line search with second-order
// corrections (sec. 2.3-2.4, algorithm A); the bound multipliers kept
// within kappa_Sigma of mu / slack (eq. 16). The barrier parameter is
// monotone (Fiacco-McCormick, eq. 7). Termination by the optimality error
// E_0 with Ipopt's scaling s_d, s_c (eq. 5-6), the tolerances being the
// run's. No feasibility restoration phase: where the line search would
// enter one (alpha below alpha_min), the solve stops as diverged and says
// so.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "block_kkt.h"
#include "trajbench/numbers.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

using solvers::BlockKkt;
using solvers::Inertia;

constexpr double kInf = std::numeric_limits<double>::infinity();

bool Finite(double v) { return std::abs(v) < kInfinity; }

class StagewiseIp final : public SolverBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "stagewise-ip";
    m.version = "0.1";
    m.backend_version =
        "block elimination over the stage view, Bunch-Kaufman "
        "(Eigen " TRAJBENCH_EIGEN_VERSION ")";
    m.description =
        "primal-dual interior point with filter line search (after Ipopt), "
        "its KKT systems factorized stage by stage through the NLP's stage "
        "view";
    m.capabilities = kNeedsExactHessian;
    auto real = [](const char* name, const char* value, const char* what,
                   double lo, bool open) {
      return OptionSpec{.name = name,
                        .type = OptionType::kDouble,
                        .default_value = value,
                        .description = what,
                        .minimum = lo,
                        .minimum_open = open};
    };
    m.options = {
        real("mu_init", "0.1", "the first barrier parameter", 0, true),
        real("kappa_mu", "0.2", "mu's linear decrease factor (eq. 7)", 0, true),
        real("theta_mu", "1.5", "mu's superlinear exponent (eq. 7)", 1, true),
        real("kappa_eps", "10",
             "mu decreases once E_mu <= kappa_eps mu (algorithm A, A-3)", 0,
             true),
        real("tau_min", "0.99", "the fraction to the boundary's least tau", 0,
             true),
        real("bound_push", "0.01",
             "the initial point's least distance to a bound, relative", 0,
             true),
        real("bound_relax_factor", "1e-8",
             "every bound relaxed by this, relative to max(1, |bound|)", 0,
             false),
        real("first_hessian_perturbation", "1e-4",
             "the first delta_w of inertia correction", 0, true),
        {.name = "max_soc",
         .type = OptionType::kInt,
         .default_value = "4",
         .description = "second-order corrections per line search",
         .minimum = 0},
        {.name = "dense_max",
         .type = OptionType::kInt,
         .default_value = "2000",
         .description =
             "an NLP without a stage view is solved with its KKT matrix as "
             "one dense block up to this many rows (n + m), else skipped",
         .minimum = 1},
        {.name = "max_refinement",
         .type = OptionType::kInt,
         .default_value = "5",
         .description = "iterative refinement steps per KKT solve",
         .minimum = 0},
    };
    return m;
  }

  explicit StagewiseIp(const Options& options) : options_(options) {}

 protected:
  void DoSolve(Nlp& nlp, const SolveSettings& settings,
               SolveResult* result) override;

 private:
  Options options_;
};

// The slack of a point to its bound, never below a tiny positive (the
// fraction to the boundary keeps them positive; rounding may not).
double Slack(double v) { return std::max(v, 1e-300); }

// Of v in [lo, hi] with bound multipliers z_lo, z_hi, over the finite
// sides: Sigma = z_lo / (v - lo) + z_hi / (hi - v), and the log barrier's
// derivative -mu / (v - lo) + mu / (hi - v) (eq. 13).
void BarrierTerms(double v, double lo, double hi, double z_lo, double z_hi,
                  double mu, double* sigma, double* gradient) {
  *sigma = *gradient = 0;
  if (Finite(lo)) {
    *sigma += z_lo / Slack(v - lo);
    *gradient -= mu / Slack(v - lo);
  }
  if (Finite(hi)) {
    *sigma += z_hi / Slack(hi - v);
    *gradient += mu / Slack(hi - v);
  }
}

// The step of a bound multiplier z whose slack to its bound is `slack`,
// when the slack moves by d (eq. 12): (mu - z slack - z d) / slack.
double MultiplierStep(double z, double slack, double d, double mu) {
  return (mu - z * slack - z * d) / slack;
}

void StagewiseIp::DoSolve(Nlp& nlp, const SolveSettings& settings,
                          SolveResult* result) {
  for (const auto& [k, v] : options_.values()) {
    result->settings.emplace_back(k, v);
  }
  const NlpDims d = nlp.dims();
  const int n = d.n, m = d.m;
  // Without a stage view, the whole KKT matrix is one dense block, up to
  // dense_max rows; beyond, the NLP is skipped.
  StageView view;
  const bool staged = nlp.Stages(&view);
  const int dense_max = options_.GetInt("dense_max");
  if (!staged) {
    if (n + m > dense_max) {
      result->status = SolveStatus::kSkipped;
      result->native_message =
          "the NLP has no stage view (single shooting, or an NLP not made by "
          "a staged transcription), and its KKT matrix (" +
          std::to_string(n + m) +
          " rows) exceeds dense_max = " + std::to_string(dense_max);
      return;
    }
    view.var_begin = {0, n};
    view.row_begin = {0, m};
  }
  result->settings.emplace_back("kkt", staged ? "stages" : "dense");
  const auto start_time = std::chrono::steady_clock::now();
  const double mu_init = options_.GetDouble("mu_init");
  const double kappa_mu = options_.GetDouble("kappa_mu");
  const double theta_mu = options_.GetDouble("theta_mu");
  const double kappa_eps = options_.GetDouble("kappa_eps");
  const double tau_min = options_.GetDouble("tau_min");
  const double push = options_.GetDouble("bound_push");
  const double relax = options_.GetDouble("bound_relax_factor");
  const double delta_w0 = options_.GetDouble("first_hessian_perturbation");
  const int max_soc = options_.GetInt("max_soc");
  const int max_refinement = options_.GetInt("max_refinement");
  const double tol = settings.optimality_tolerance;
  const double constr_viol_tol = settings.feasibility_tolerance;
  // Ipopt's defaults for the unscaled tests (sec. 3.9 of its options).
  const double dual_inf_tol = 1.0, compl_inf_tol = 1e-4;

  std::vector<double> xl(n), xu(n), gl(m), gu(m);
  nlp.Bounds(xl.data(), xu.data(), gl.data(), gu.data());
  auto relaxed = [&](double b, double sign) {
    return Finite(b) ? b + sign * relax * std::max(1.0, std::abs(b)) : b;
  };
  std::vector<char> eq(m), fixed(n);
  for (int r = 0; r < m; ++r) eq[r] = gl[r] == gu[r];
  // A fixed variable is a parameter of the NLP (Ipopt's make_parameter):
  // it keeps its value, its rows and columns of K are zero but for a 1 on
  // the diagonal, and it has no bound multipliers (the host computes them
  // from stationarity).
  std::vector<double> fixed_value(n);
  for (int j = 0; j < n; ++j) {
    fixed[j] = xl[j] == xu[j];
    fixed_value[j] = xl[j];
    if (fixed[j]) {
      xl[j] = -kInf;
      xu[j] = kInf;
    }
    xl[j] = relaxed(xl[j], -1);
    xu[j] = relaxed(xu[j], +1);
  }
  std::vector<double> sl(m, -kInf), su(m, kInf);
  for (int r = 0; r < m; ++r) {
    if (!eq[r]) {
      sl[r] = relaxed(gl[r], -1);
      su[r] = relaxed(gu[r], +1);
    }
  }
  // Inside the bounds by bound_push (eq. 14, bound_frac = bound_push).
  auto inside = [&](double v, double lo, double hi) {
    double pl = Finite(lo) ? push * std::max(1.0, std::abs(lo)) : 0;
    double pu = Finite(hi) ? push * std::max(1.0, std::abs(hi)) : 0;
    if (Finite(lo) && Finite(hi)) {
      pl = std::min(pl, push * (hi - lo));
      pu = std::min(pu, push * (hi - lo));
    }
    if (Finite(lo)) v = std::max(v, lo + pl);
    if (Finite(hi)) v = std::min(v, hi - pu);
    return v;
  };

  std::vector<double> x(n), s(m, 0.0), y(m, 0.0), zl(n, 0.0), zu(n, 0.0),
      vl(m, 0.0), vu(m, 0.0);
  nlp.InitialPoint(x.data());
  for (int j = 0; j < n; ++j) {
    x[j] = fixed[j] ? fixed_value[j] : inside(x[j], xl[j], xu[j]);
    if (Finite(xl[j])) zl[j] = 1;
    if (Finite(xu[j])) zu[j] = 1;
  }
  std::vector<double> g(m), grad(n), jac(d.nnz_jac), hess(d.nnz_hess),
      jac_k(d.nnz_jac), hess_k(d.nnz_hess);
  std::vector<int> jr(d.nnz_jac), jc(d.nnz_jac), hr(d.nnz_hess), hc(d.nnz_hess);
  nlp.JacobianStructure(jr.data(), jc.data());
  nlp.HessianStructure(hr.data(), hc.data());
  BlockKkt kkt(view, d, jr.data(), jc.data(), hr.data(), hc.data());

  // The last evaluation's status: a fatal one (the NLP cannot go on) ends
  // the solve as an error, an evaluation error as kEvalError unless the line
  // search can step back from it.
  EvalStatus eval_status = EvalStatus::kOk;
  auto ok = [&](EvalStatus st) {
    eval_status = st;
    return st == EvalStatus::kOk;
  };
  auto fail_eval = [&](const char* what) {
    result->status = eval_status == EvalStatus::kFatal
                         ? SolveStatus::kError
                         : SolveStatus::kEvalError;
    result->native_message = std::string(what) + ": " + nlp.last_error();
  };
  double f = 0;
  if (!ok(nlp.EvalG(x.data(), g.data()))) {
    return fail_eval("g at the initial point");
  }
  for (int r = 0; r < m; ++r) {
    if (!eq[r]) {
      s[r] = inside(g[r], sl[r], su[r]);
      if (Finite(sl[r])) vl[r] = 1;
      if (Finite(su[r])) vu[r] = 1;
    }
  }

  // c(x, s) from g.
  auto constraints = [&](const std::vector<double>& gv,
                         const std::vector<double>& sv,
                         std::vector<double>* c) {
    for (int r = 0; r < m; ++r) (*c)[r] = eq[r] ? gv[r] - gl[r] : gv[r] - sv[r];
  };
  auto theta_of = [&](const std::vector<double>& c) {
    double t = 0;
    for (double v : c) t += std::abs(v);
    return t;
  };
  // The barrier function phi_mu (eq. 3).
  auto phi_of = [&](double fv, const std::vector<double>& xv,
                    const std::vector<double>& sv, double mu) {
    double p = fv;
    for (int j = 0; j < n; ++j) {
      if (Finite(xl[j])) p -= mu * std::log(Slack(xv[j] - xl[j]));
      if (Finite(xu[j])) p -= mu * std::log(Slack(xu[j] - xv[j]));
    }
    for (int r = 0; r < m; ++r) {
      if (eq[r]) continue;
      if (Finite(sl[r])) p -= mu * std::log(Slack(sv[r] - sl[r]));
      if (Finite(su[r])) p -= mu * std::log(Slack(su[r] - sv[r]));
    }
    return p;
  };

  std::vector<double> c(m), dual_x(n), dual_s(m);
  // The residuals at the current iterate; returns false on an evaluation
  // error.
  // With have_f_g, f and g are already those of x (the line search's).
  auto evaluate = [&](bool have_f_g) {
    if ((!have_f_g && (!ok(nlp.EvalF(x.data(), &f)) ||
                       !ok(nlp.EvalG(x.data(), g.data())))) ||
        !ok(nlp.EvalGradF(x.data(), grad.data())) ||
        !ok(nlp.EvalJacobian(x.data(), jac.data())) ||
        !ok(nlp.EvalHessian(x.data(), 1.0, y.data(), hess.data()))) {
      return false;
    }
    constraints(g, s, &c);
    for (int j = 0; j < n; ++j) dual_x[j] = grad[j] - zl[j] + zu[j];
    for (int e = 0; e < d.nnz_jac; ++e) dual_x[jc[e]] += jac[e] * y[jr[e]];
    for (int r = 0; r < m; ++r) {
      dual_s[r] = eq[r] ? 0.0 : -y[r] - vl[r] + vu[r];
    }
    for (int j = 0; j < n; ++j) {
      if (fixed[j]) dual_x[j] = 0;
    }
    // K's values without the fixed variables.
    for (int e = 0; e < d.nnz_jac; ++e) {
      if (fixed[jc[e]])
        jac_k[e] = 0;
      else
        jac_k[e] = jac[e];
    }
    for (int e = 0; e < d.nnz_hess; ++e) {
      hess_k[e] = fixed[hr[e]] || fixed[hc[e]] ? 0 : hess[e];
    }
    return true;
  };
  struct Errors {
    double dual, primal, compl_, scaled;
  };
  // E_mu (eq. 5), with the unscaled parts.
  auto errors = [&](double mu) {
    double l1 = 0, z1 = 0;
    int nz = 0;
    for (int r = 0; r < m; ++r) {
      l1 += std::abs(y[r]);
      z1 += vl[r] + vu[r];
      nz += (vl[r] > 0) + (vu[r] > 0);
    }
    for (int j = 0; j < n; ++j) {
      z1 += zl[j] + zu[j];
      nz += (zl[j] > 0) + (zu[j] > 0);
    }
    const double smax = 100;
    const double sd = std::max(smax, (l1 + z1) / std::max(1, m + nz)) / smax;
    const double sc = std::max(smax, z1 / std::max(1, nz)) / smax;
    Errors e{0, 0, 0, 0};
    for (double v : dual_x) e.dual = std::max(e.dual, std::abs(v));
    for (double v : dual_s) e.dual = std::max(e.dual, std::abs(v));
    for (double v : c) e.primal = std::max(e.primal, std::abs(v));
    for (int j = 0; j < n; ++j) {
      if (Finite(xl[j])) {
        e.compl_ = std::max(e.compl_, std::abs(zl[j] * (x[j] - xl[j]) - mu));
      }
      if (Finite(xu[j])) {
        e.compl_ = std::max(e.compl_, std::abs(zu[j] * (xu[j] - x[j]) - mu));
      }
    }
    for (int r = 0; r < m; ++r) {
      if (eq[r]) continue;
      if (Finite(sl[r])) {
        e.compl_ = std::max(e.compl_, std::abs(vl[r] * (s[r] - sl[r]) - mu));
      }
      if (Finite(su[r])) {
        e.compl_ = std::max(e.compl_, std::abs(vu[r] * (su[r] - s[r]) - mu));
      }
    }
    e.scaled = std::max({e.dual / sd, e.primal, e.compl_ / sc});
    return e;
  };

  double mu = mu_init;
  double tau = std::max(tau_min, 1 - mu);
  std::vector<std::pair<double, double>> filter;
  double delta_w_last = 0;
  double delta_w_step = 0;  // The last step's, for the history.
  std::vector<double> dw(n), dc(m), dx(n), ds(m), dy(m), dzl(n), dzu(n), dvl(m),
      dvu(m), sigma_s(m), r_s(m), barrier_x(n), barrier_s(m);
  std::vector<double> xt(n), st(m), gt(m), ct(m), c_soc(m), dwv(n),
      solution(n + m), rhs_x(n), dx0(n), ds0(m), dy0(m);
  if (!evaluate(false)) return fail_eval("the initial point");
  // The initial constraint multipliers (sec. 3.6): the least-squares ones,
  // from [I J^T; J 0] (w, y) = -(grad f - z_L + z_U, 0), kept if at most
  // constr_mult_init_max = 1000, else zero.
  {
    std::vector<double> ones(n, 1.0), zero_rows(m, 0.0);
    for (int r = 0; r < m; ++r) zero_rows[r] = 1e-12;
    kkt.Factorize(jac_k.data(), std::vector<double>(d.nnz_hess, 0.0).data(),
                  ones.data(), zero_rows.data());
    const Inertia in = kkt.inertia();
    if (in.positive == n && in.negative == m) {
      for (int j = 0; j < n; ++j) {
        solution[j] = fixed[j] ? 0.0 : -(grad[j] - zl[j] + zu[j]);
      }
      std::fill(solution.begin() + n, solution.end(), 0.0);
      kkt.Solve(solution.data(), max_refinement);
      double largest = 0;
      for (int r = 0; r < m; ++r) {
        largest = std::max(largest, std::abs(solution[n + r]));
      }
      if (largest <= 1000) {
        std::copy(solution.begin() + n, solution.end(), y.begin());
        if (!evaluate(false)) return fail_eval("the initial point");
      }
    }
  }
  const double theta0 = theta_of(c);
  const double theta_max = 1e4 * std::max(1.0, theta0);
  const double theta_min = 1e-4 * std::max(1.0, theta0);
  // Filter line search constants (sec. 2.3 and 3.2).
  const double gamma_theta = 1e-5, gamma_phi = 1e-8, delta = 1, s_theta = 1.1,
               s_phi = 2.3, eta_phi = 1e-8, kappa_soc = 0.99,
               gamma_alpha = 0.05, kappa_sigma = 1e10;

  int iter = 0, factorizations = 0, wrong_inertia_streak = 0;
  bool hessian_degenerate = false;
  double alpha_primal = 0, alpha_dual = 0;
  for (;; ++iter) {
    const Errors e0 = errors(0);
    result->history.push_back({iter, f, e0.primal, e0.dual, mu, alpha_primal,
                               alpha_dual, delta_w_step});
    if (e0.scaled <= tol && e0.primal <= constr_viol_tol &&
        e0.dual <= dual_inf_tol && e0.compl_ <= compl_inf_tol) {
      result->status = SolveStatus::kSolved;
      result->native_message = "optimal (E_0 within tol)";
      break;
    }
    if (iter >= settings.max_iterations) {
      result->status = SolveStatus::kIterationLimit;
      result->native_message = "iteration limit";
      break;
    }
    if (settings.max_wall_time > 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                      start_time)
                .count() > settings.max_wall_time) {
      result->status = SolveStatus::kTimeLimit;
      result->native_message = "wall time limit";
      break;
    }
    // Algorithm A, A-3: decrease mu while the barrier problem is solved.
    while (mu > tol / 10 && errors(mu).scaled <= kappa_eps * mu) {
      mu = std::max(tol / 10, std::min(kappa_mu * mu, std::pow(mu, theta_mu)));
      tau = std::max(tau_min, 1 - mu);
      filter.clear();
    }

    // The Newton system (eq. 13), slacks eliminated.
    // barrier_x, barrier_s: the log barrier's gradient, kept for the line
    // search's grad phi_mu^T d.
    for (int j = 0; j < n; ++j) {
      double sig = 0;
      BarrierTerms(x[j], xl[j], xu[j], zl[j], zu[j], mu, &sig, &barrier_x[j]);
      dw[j] = fixed[j] ? 1.0 : sig;
      // -(grad phi_mu + J^T y).
      rhs_x[j] = fixed[j] ? 0.0 : -(dual_x[j] + zl[j] - zu[j] + barrier_x[j]);
    }
    for (int r = 0; r < m; ++r) {
      sigma_s[r] = barrier_s[r] = 0;
      if (!eq[r]) {
        BarrierTerms(s[r], sl[r], su[r], vl[r], vu[r], mu, &sigma_s[r],
                     &barrier_s[r]);
      }
      r_s[r] = eq[r] ? 0.0 : -y[r] + barrier_s[r];
    }
    // Inertia correction (algorithm IC).
    // Ipopt's degeneracy heuristic (its PDPerturbationHandler,
    // degen_iters_max = 3): once the unregularized matrix has had the
    // wrong inertia in three consecutive iterations, the Hessian counts as
    // degenerate, and every later iteration starts from a third of the
    // last regularization instead of a futile factorization without.
    double delta_w = hessian_degenerate && delta_w_last > 0
                         ? std::max(1e-20, delta_w_last / 3)
                         : 0,
           delta_c = 0;
    const bool tried_unregularized = delta_w == 0;
    bool factorized = false;
    for (int attempt = 0; attempt < 60; ++attempt) {
      for (int j = 0; j < n; ++j) dwv[j] = fixed[j] ? 1.0 : dw[j] + delta_w;
      for (int r = 0; r < m; ++r) {
        dc[r] = eq[r] ? delta_c : 1 / (sigma_s[r] + delta_w) + delta_c;
      }
      kkt.Factorize(jac_k.data(), hess_k.data(), dwv.data(), dc.data());
      ++factorizations;
      const Inertia in = kkt.inertia();
      if (in.positive == n && in.negative == m && in.zero == 0) {
        factorized = true;
        break;
      }
      if (in.zero > 0 && delta_c == 0) delta_c = 1e-8 * std::pow(mu, 0.25);
      if (delta_w == 0) {
        delta_w =
            delta_w_last == 0 ? delta_w0 : std::max(1e-20, delta_w_last / 3);
      } else {
        delta_w *= delta_w_last == 0 ? 100 : 8;
      }
      if (delta_w > 1e40) break;
    }
    if (!factorized) {
      result->status = SolveStatus::kDiverged;
      result->native_message =
          "inertia correction failed: the KKT matrix kept the wrong inertia "
          "up to delta_w = 1e40";
      break;
    }
    if (delta_w > 0) delta_w_last = delta_w;
    delta_w_step = delta_w;
    if (tried_unregularized) {
      wrong_inertia_streak = delta_w > 0 ? wrong_inertia_streak + 1 : 0;
      hessian_degenerate = wrong_inertia_streak >= 3;
    }
    // The step.
    // The step for the constraint residual c_rhs (c, or a second-order
    // correction's), the gradient part rhs_x being the same.
    auto solve_step = [&](const std::vector<double>& c_rhs) {
      std::copy(rhs_x.begin(), rhs_x.end(), solution.begin());
      for (int r = 0; r < m; ++r) {
        solution[n + r] =
            eq[r] ? -c_rhs[r] : -c_rhs[r] - r_s[r] / (sigma_s[r] + delta_w);
      }
      kkt.Solve(solution.data(), max_refinement);
      for (int j = 0; j < n; ++j) dx[j] = solution[j];
      for (int r = 0; r < m; ++r) dy[r] = solution[n + r];
      for (int r = 0; r < m; ++r) {
        ds[r] = eq[r] ? 0 : (dy[r] - r_s[r]) / (sigma_s[r] + delta_w);
      }
    };
    solve_step(c);
    // The bound multipliers' steps (eq. 12).
    auto dual_steps = [&]() {
      for (int j = 0; j < n; ++j) {
        dzl[j] = Finite(xl[j])
                     ? MultiplierStep(zl[j], Slack(x[j] - xl[j]), dx[j], mu)
                     : 0;
        dzu[j] = Finite(xu[j])
                     ? MultiplierStep(zu[j], Slack(xu[j] - x[j]), -dx[j], mu)
                     : 0;
      }
      for (int r = 0; r < m; ++r) {
        dvl[r] = !eq[r] && Finite(sl[r])
                     ? MultiplierStep(vl[r], Slack(s[r] - sl[r]), ds[r], mu)
                     : 0;
        dvu[r] = !eq[r] && Finite(su[r])
                     ? MultiplierStep(vu[r], Slack(su[r] - s[r]), -ds[r], mu)
                     : 0;
      }
    };
    dual_steps();
    // Fraction to the boundary (eq. 15).
    auto max_step =
        [&](const std::vector<double>& px, const std::vector<double>& dpx,
            const std::vector<double>& ps, const std::vector<double>& dps) {
          double a = 1;
          for (int j = 0; j < n; ++j) {
            if (Finite(xl[j]) && dpx[j] < 0) {
              a = std::min(a, -tau * (px[j] - xl[j]) / dpx[j]);
            }
            if (Finite(xu[j]) && dpx[j] > 0) {
              a = std::min(a, tau * (xu[j] - px[j]) / dpx[j]);
            }
          }
          for (int r = 0; r < m; ++r) {
            if (eq[r]) continue;
            if (Finite(sl[r]) && dps[r] < 0) {
              a = std::min(a, -tau * (ps[r] - sl[r]) / dps[r]);
            }
            if (Finite(su[r]) && dps[r] > 0) {
              a = std::min(a, tau * (su[r] - ps[r]) / dps[r]);
            }
          }
          return a;
        };
    auto max_dual = [&]() {
      double a = 1;
      auto cap = [&](double v, double dv) {
        if (v > 0 && dv < 0) a = std::min(a, -tau * v / dv);
      };
      for (int j = 0; j < n; ++j) cap(zl[j], dzl[j]), cap(zu[j], dzu[j]);
      for (int r = 0; r < m; ++r) cap(vl[r], dvl[r]), cap(vu[r], dvu[r]);
      return a;
    };
    const double alpha_max = max_step(x, dx, s, ds);
    // Filter line search (algorithm A, A-5).
    const double theta = theta_of(c);
    const double phi = phi_of(f, x, s, mu);
    double grad_phi_d = 0;
    for (int j = 0; j < n; ++j) grad_phi_d += (grad[j] + barrier_x[j]) * dx[j];
    for (int r = 0; r < m; ++r) grad_phi_d += barrier_s[r] * ds[r];
    const bool switching_possible = grad_phi_d < 0;
    auto in_filter = [&](double th, double ph) {
      for (const auto& [ft, fp] : filter) {
        if (th >= ft && ph >= fp) return true;
      }
      return false;
    };
    double alpha_min = gamma_theta;
    if (grad_phi_d < 0) {
      alpha_min = std::min(gamma_theta, gamma_phi * theta / -grad_phi_d);
      if (theta <= theta_min) {
        alpha_min = std::min(alpha_min, delta * std::pow(theta, s_theta) /
                                            std::pow(-grad_phi_d, s_phi));
      }
    }
    alpha_min *= gamma_alpha;
    // Tries the trial point (xt, st); true if accepted, with *f_type for a
    // step that met the switching condition and Armijo (no filter entry).
    double ft = 0;
    auto acceptable = [&](double alpha, bool* f_type) {
      if (!ok(nlp.EvalF(xt.data(), &ft)) ||
          !ok(nlp.EvalG(xt.data(), gt.data()))) {
        return false;
      }
      constraints(gt, st, &ct);
      const double th = theta_of(ct), ph = phi_of(ft, xt, st, mu);
      if (!std::isfinite(ph) || th > theta_max || in_filter(th, ph)) {
        return false;
      }
      const bool switching =
          switching_possible && alpha * std::pow(-grad_phi_d, s_phi) >
                                    delta * std::pow(theta, s_theta);
      if (theta <= theta_min && switching) {
        *f_type = ph <= phi + eta_phi * alpha * grad_phi_d;
        return *f_type;
      }
      *f_type = false;
      return th <= (1 - gamma_theta) * theta || ph <= phi - gamma_phi * theta;
    };
    double alpha = alpha_max;
    bool accepted = false, f_type = false;
    for (int trial = 0; alpha >= alpha_min; ++trial, alpha /= 2) {
      for (int j = 0; j < n; ++j) xt[j] = x[j] + alpha * dx[j];
      for (int r = 0; r < m; ++r) st[r] = s[r] + alpha * ds[r];
      if (acceptable(alpha, &f_type)) {
        accepted = true;
        break;
      }
      if (eval_status == EvalStatus::kFatal) break;
      // Second-order correction (sec. 2.4) after a first trial that did
      // not reduce the infeasibility.
      if (trial == 0 && max_soc > 0 && theta_of(ct) >= theta) {
        dx0 = dx, ds0 = ds, dy0 = dy;
        double alpha_soc = alpha, theta_old = theta_of(ct);
        for (int r = 0; r < m; ++r) c_soc[r] = alpha * c[r] + ct[r];
        for (int p = 0; p < max_soc && !accepted; ++p) {
          solve_step(c_soc);
          alpha_soc = max_step(x, dx, s, ds);
          for (int j = 0; j < n; ++j) xt[j] = x[j] + alpha_soc * dx[j];
          for (int r = 0; r < m; ++r) st[r] = s[r] + alpha_soc * ds[r];
          if (acceptable(alpha, &f_type)) {
            accepted = true;
            alpha = alpha_soc;
            break;
          }
          const double theta_soc = theta_of(ct);
          if (theta_soc > kappa_soc * theta_old) break;
          theta_old = theta_soc;
          for (int r = 0; r < m; ++r) c_soc[r] = alpha_soc * c_soc[r] + ct[r];
        }
        if (accepted) break;
        dx = dx0, ds = ds0, dy = dy0;
      }
    }
    if (eval_status == EvalStatus::kFatal) {
      fail_eval("a trial point");
      break;
    }
    if (!accepted) {
      result->status = SolveStatus::kDiverged;
      result->native_message =
          "the line search reached alpha_min: Ipopt would enter its "
          "feasibility restoration phase, which stagewise-ip does not have";
      break;
    }
    if (!f_type)
      filter.emplace_back((1 - gamma_theta) * theta, phi - gamma_phi * theta);
    // The duals: the step of the corrected direction where there was one.
    dual_steps();
    const double az = max_dual();
    x = xt;
    s = st;
    for (int r = 0; r < m; ++r) y[r] += alpha * dy[r];
    for (int j = 0; j < n; ++j) {
      zl[j] += az * dzl[j];
      zu[j] += az * dzu[j];
    }
    for (int r = 0; r < m; ++r) {
      vl[r] += az * dvl[r];
      vu[r] += az * dvu[r];
    }
    // Eq. 16: the bound multipliers within kappa_sigma of mu / slack.
    auto clamp = [&](double& z, double slack) {
      const double sl_ = Slack(slack);
      z = std::clamp(z, mu / (kappa_sigma * sl_), kappa_sigma * mu / sl_);
    };
    for (int j = 0; j < n; ++j) {
      if (Finite(xl[j])) clamp(zl[j], x[j] - xl[j]);
      if (Finite(xu[j])) clamp(zu[j], xu[j] - x[j]);
    }
    for (int r = 0; r < m; ++r) {
      if (eq[r]) continue;
      if (Finite(sl[r])) clamp(vl[r], s[r] - sl[r]);
      if (Finite(su[r])) clamp(vu[r], su[r] - s[r]);
    }
    alpha_primal = alpha;
    alpha_dual = az;
    f = ft;
    g = gt;
    if (!evaluate(true)) {
      fail_eval("an accepted point");
      break;
    }
  }
  result->native_message +=
      " (" + std::to_string(factorizations) + " factorizations)";
  result->iterations = iter;
  result->objective = f;
  result->z = x;
  result->multipliers.constraints = y;
  result->multipliers.lower = zl;
  result->multipliers.upper = zu;
  result->settings.emplace_back("tol", FormatNumber(tol));
  result->settings.emplace_back("constr_viol_tol",
                                FormatNumber(constr_viol_tol));
  result->settings.emplace_back("dual_inf_tol", FormatNumber(dual_inf_tol));
  result->settings.emplace_back("compl_inf_tol", FormatNumber(compl_inf_tol));
  result->settings.emplace_back("max_iter",
                                std::to_string(settings.max_iterations));
}

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::StagewiseIp);
