// An out-of-tree solver plugin: a compact dense primal-dual interior-point
// method for any NLP of nlp.h. What it shows a plugin author:
//  - registration: a class derived from trajbench::SolverBase (which turns
//    exceptions into status kError) with `static PluginMeta Meta()` and a
//    constructor from the resolved Options, and the TRAJBENCH_PLUGIN line;
//  - options with explicit defaults and allowed intervals: the host checks
//    every value before it creates the solver, so the constructor only reads;
//  - capability bits: kNeedsExactHessian (the host skips cells whose
//    transcription has no Hessian) and kNeedsDenseDerivatives with
//    PluginMeta::max_variables (the host skips NLPs with more variables);
//  - filling SolveResult: status and message, point, multipliers in kkt.h's
//    sign convention, per-iteration history, and every setting it ran with.
// An example, not a production solver: the KKT matrix is dense, so each
// iteration costs O((n + m)^3) time and O((n + m)^2) memory, and there is no
// feasibility restoration phase (a failed line search ends the solve).
//
// The method (N&W: Nocedal and Wright, Numerical Optimization, 2nd ed.,
// 2006, ch. 19; W&B: Waechter and Biegler, Math. Program. 106:25-57, 2006):
//  - variables x = (z_F, s): the free variables (a fixed one, z_l == z_u, is
//    held at its value) and a slack per inequality row, bounded by the row's
//    g_l <= s <= g_u; constraints c(x) = 0, c_i = g_i(z) - g_l,i on an
//    equality row and g_i(z) - s_i on an inequality row;
//  - barrier problems min phi_mu(x) = f - mu sum ln(distance to each finite
//    bound) s.t. c(x) = 0, by Newton steps on the primal-dual equations with
//    the bound multipliers v_L, v_U eliminated (N&W section 19.3, W&B
//    section 2.2):
//      [W + Sigma + delta_w I  A^T       ] [dx]    [grad phi_mu + A^T y]
//      [A                      -delta_c I] [dy] = -[c                  ],
//    W the Hessian of the Lagrangian, A = dc/dx, Sigma = V_L / (X - X_L) +
//    V_U / (X_U - X), by a dense LU factorization with partial pivoting;
//  - fraction to the boundary with tau = max(0.99, 1 - mu), separate primal
//    and dual step sizes, and W&B's filter line search with one
//    second-order correction (N&W sections 15.4 and 15.6);
//  - the monotone (Fiacco-McCormick) barrier update of W&B (7).
#include <trajbench/plugin.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace {

namespace tb = ::trajbench;
using Eigen::MatrixXd;
using Eigen::VectorXd;
constexpr double kEpsilon = std::numeric_limits<double>::epsilon();

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

class ExampleInteriorPoint final : public tb::SolverBase {
 public:
  static tb::PluginMeta Meta() {
    tb::PluginMeta m;
    m.name = "example-interior-point";
    m.version = "0.1";
    m.backend_version = "Eigen " TRAJBENCH_EIGEN_VERSION " PartialPivLU";
    m.description =
        "example: dense primal-dual interior point, filter line search "
        "(not for production: O((n + m)^3) per iteration)";
    m.capabilities = tb::kNeedsExactHessian | tb::kNeedsDenseDerivatives;
    // The KKT matrix and its LU factor are dense squares of side n + m +
    // (inequality rows): 2 x 128 MB and ~4e10 flops per factorization at side
    // 4000.
    m.max_variables = 2000;
    // A real option on the open interval (lo, hi).
    auto real = [](const char* name, const char* value, const char* what,
                   double lo, double hi) {
      return tb::OptionSpec{.name = name,
                            .type = tb::OptionType::kDouble,
                            .default_value = value,
                            .description = what,
                            .minimum = lo,
                            .maximum = hi,
                            .minimum_open = true,
                            .maximum_open = true};
    };
    const double inf = tb::kInfinity;
    m.options = {
        real("mu_init", "0.1", "initial barrier parameter", 0, inf),
        real("kappa_mu", "0.2", "linear decrease factor of mu (W&B (7))", 0, 1),
        real("bound_push", "0.01",
             "relative distance the start is moved inside its bounds (W&B "
             "section 3.6, kappa_1 = kappa_2)",
             0, 0.5),
        real("max_regularization", "1e20",
             "largest delta_w tried before the step fails", 0, inf),
    };
    return m;
  }

  explicit ExampleInteriorPoint(const tb::Options& options)
      : options_(options) {}

 protected:
  void DoSolve(tb::Nlp& nlp, const tb::SolveSettings& settings,
               tb::SolveResult* result) override {
    const double mu_init = options_.GetDouble("mu_init");
    const double kappa_mu = options_.GetDouble("kappa_mu");
    const double push = options_.GetDouble("bound_push");
    const double max_reg = options_.GetDouble("max_regularization");
    const double opt_tol = settings.optimality_tolerance;
    const double feas_tol = settings.feasibility_tolerance;
    auto& rec = result->settings;
    for (const auto& [k, v] : options_.values()) rec.emplace_back(k, v);
    rec.emplace_back("optimality_tolerance", Num(opt_tol));
    rec.emplace_back("feasibility_tolerance", Num(feas_tol));
    rec.emplace_back("max_iterations", std::to_string(settings.max_iterations));
    rec.emplace_back("max_wall_time", Num(settings.max_wall_time));
    if (!nlp.has_hessian()) {
      result->status = tb::SolveStatus::kError;
      result->native_message =
          "example-interior-point needs the NLP's exact Hessian of the "
          "Lagrangian, which this NLP does not provide";
      return;
    }
    const auto start = std::chrono::steady_clock::now();
    const tb::NlpDims d = nlp.dims();
    const int n = d.n, m = d.m;
    std::vector<double> zl(n), zu(n), gl(m), gu(m), lo, hi;
    nlp.Bounds(zl.data(), zu.data(), gl.data(), gu.data());
    std::vector<int> jr(d.nnz_jac), jc(d.nnz_jac), hr(d.nnz_hess),
        hc(d.nnz_hess);
    nlp.JacobianStructure(jr.data(), jc.data());
    nlp.HessianStructure(hr.data(), hc.data());
    // x = (z_F, s) within lo <= x <= hi: col[j] is z_j's index in x (-1:
    // fixed), slack[i] that of row i's slack (-1: an equality row).
    std::vector<int> col(n, -1), slack(m, -1);
    auto add = [&](int* index, double l, double u) {
      if (l > u) {
        throw std::runtime_error("inconsistent bounds (lower > upper)");
      }
      if (l == u) return;
      *index = static_cast<int>(lo.size());
      lo.push_back(l), hi.push_back(u);
    };
    for (int j = 0; j < n; ++j) add(&col[j], zl[j], zu[j]);
    for (int i = 0; i < m; ++i) add(&slack[i], gl[i], gu[i]);
    // The work space, allocated once; kkt's lower left block is A = dc/dx.
    const int nx = static_cast<int>(lo.size()), nk = nx + m;
    const VectorXd xl = Eigen::Map<VectorXd>(lo.data(), nx);
    const VectorXd xu = Eigen::Map<VectorXd>(hi.data(), nx);
    // 1 where a bound is finite, else 0.
    const VectorXd fl = xl.array().isFinite().cast<double>().matrix();
    const VectorXd fu = xu.array().isFinite().cast<double>().matrix();
    VectorXd x(nx), xt(nx), gx(nx), dl(nx), du(nx), sigma(nx), hdiag(nx),
        grad_phi(nx), dvl(nx), dvu(nx), z(n), zt(n), grad(n), g(m), gt(m), c(m),
        ct(m), rhs(nk), dk(nk), scale(nk), jac(d.nnz_jac), hess(d.nnz_hess);
    VectorXd y = VectorXd::Zero(m), vl = fl, vu = fu;  // v: 1 (W&B 3.6).
    MatrixXd kkt(nk, nk);
    Eigen::PartialPivLU<MatrixXd> lu(nk);
    auto to_z = [&](const VectorXd& xs, VectorXd* zs) {
      for (int j = 0; j < n; ++j) (*zs)[j] = col[j] < 0 ? zl[j] : xs[col[j]];
    };
    auto residual = [&](const VectorXd& xs, const VectorXd& gs, VectorXd* cs) {
      for (int i = 0; i < m; ++i) {
        (*cs)[i] = gs[i] - (slack[i] >= 0 ? xs[slack[i]] : gl[i]);
      }
    };
    auto distances = [&] {  // To the finite bounds; 1 for the others.
      dl = fl.select(x - xl, 1.0);
      du = fu.select(xu - x, 1.0);
    };
    double mu = mu_init, f = 0.0;
    auto barrier = [&](const VectorXd& xs, double fs) {
      for (int i = 0; i < nx; ++i) {
        if (fl[i] > 0) fs -= mu * std::log(xs[i] - xl[i]);
        if (fu[i] > 0) fs -= mu * std::log(xu[i] - xs[i]);
      }
      return fs;
    };
    auto status = tb::SolveStatus::kSolved;
    std::string stop;
    auto failed = [&](tb::EvalStatus s) {
      if (s == tb::EvalStatus::kOk) return false;
      status = s == tb::EvalStatus::kFatal ? tb::SolveStatus::kError
                                           : tb::SolveStatus::kEvalError;
      stop = std::string("evaluation failed: ") + nlp.last_error();
      return true;
    };
    // What a Newton step needs at z besides f and g.
    auto derivatives = [&] {
      return failed(nlp.EvalGradF(z.data(), grad.data())) ||
             failed(nlp.EvalJacobian(z.data(), jac.data())) ||
             failed(nlp.EvalHessian(z.data(), 1.0, y.data(), hess.data()));
    };
    // The start, strictly inside its bounds (W&B section 3.6).
    auto inside = [&](double v, int i) {
      auto gap = [&](double b) {
        return push * std::min(xu[i] - xl[i], std::max(1.0, std::abs(b)));
      };
      if (fl[i] > 0) v = std::max(v, xl[i] + gap(xl[i]));
      if (fu[i] > 0) v = std::min(v, xu[i] - gap(xu[i]));
      return v;
    };
    nlp.InitialPoint(z.data());
    for (int j = 0; j < n; ++j) {
      if (col[j] >= 0) x[col[j]] = inside(z[j], col[j]);
    }
    to_z(x, &z);
    bool ok = !failed(nlp.EvalF(z.data(), &f)) &&
              !failed(nlp.EvalG(z.data(), g.data())) && !derivatives();
    for (int i = 0; i < m; ++i) {
      if (slack[i] >= 0) x[slack[i]] = inside(g[i], slack[i]);
    }
    double delta_last = 0.0, alpha = 0.0, alpha_z = 0.0, theta_max = 0.0;
    double theta_min = 0.0;
    std::vector<std::pair<double, double>> filter;  // (theta, phi) pairs.
    int iter = 0;
    for (; ok; ++iter) {
      // kkt = [W, A^T; A, 0] at x; its diagonal is set per regularization.
      kkt.setZero();
      for (int k = 0; k < d.nnz_hess; ++k) {
        const int r = col[hr[k]], s = col[hc[k]];
        if (r < 0 || s < 0) continue;
        kkt(r, s) += hess[k];
        if (r != s) kkt(s, r) += hess[k];
      }
      for (int k = 0; k < d.nnz_jac; ++k) {
        if (col[jc[k]] >= 0) kkt(nx + jr[k], col[jc[k]]) += jac[k];
      }
      for (int i = 0; i < m; ++i) {
        if (slack[i] >= 0) kkt(nx + i, slack[i]) = -1.0;
      }
      kkt.topRightCorner(nx, m) = kkt.bottomLeftCorner(m, nx).transpose();
      hdiag = kkt.diagonal().head(nx);
      const auto a_t = kkt.topRightCorner(nx, m);
      residual(x, g, &c);
      distances();
      gx.setZero();  // grad f in x: 0 for the slacks.
      for (int j = 0; j < n; ++j) {
        if (col[j] >= 0) gx[col[j]] = grad[j];
      }
      // Stopping test: the unscaled ||c||_inf (at least the violation of
      // g_l <= g <= g_u, s being within its bounds); the gradient of the
      // Lagrangian and the complementarity divided by s_d and s_c of W&B
      // (6), s_max = 100, like kkt.h. The history has them unscaled.
      const double primal = c.lpNorm<Eigen::Infinity>();
      const double dual = (gx + a_t * y - vl + vu).lpNorm<Eigen::Infinity>();
      const double v1 = vl.lpNorm<1>() + vu.lpNorm<1>();
      const double s_d =
          std::max(100.0, (y.lpNorm<1>() + v1) / std::max(1, nk)) / 100.0;
      const double s_c = std::max(100.0, v1 / std::max(1, nx)) / 100.0;
      auto compl_error = [&](double target) {
        double e = 0.0;
        for (int i = 0; i < nx; ++i) {
          e = std::max({e, fl[i] * std::abs(vl[i] * dl[i] - target),
                        fu[i] * std::abs(vu[i] * du[i] - target)});
        }
        return e / s_c;
      };
      result->history.push_back({iter, f, primal, dual, mu, alpha, alpha_z});
      if (primal <= feas_tol && dual / s_d <= opt_tol &&
          compl_error(0.0) <= opt_tol) {
        stop = "optimal to the requested tolerances";
        break;
      }
      const std::chrono::duration<double> elapsed =
          std::chrono::steady_clock::now() - start;
      const bool late = settings.max_wall_time > 0 &&
                        elapsed.count() > settings.max_wall_time;
      if (late || iter >= settings.max_iterations) {
        status = late ? tb::SolveStatus::kTimeLimit
                      : tb::SolveStatus::kIterationLimit;
        stop = late ? "time limit" : "iteration limit";
        break;
      }
      // Fiacco-McCormick: mu decreases while the barrier problem's error is
      // at most kappa_eps mu, kappa_eps = 10 (W&B (7), theta_mu = 1.5).
      while (mu > opt_tol / 10 &&
             std::max({dual / s_d, primal, compl_error(mu)}) <= 10.0 * mu) {
        mu = std::max(opt_tol / 10, std::min(kappa_mu * mu, std::pow(mu, 1.5)));
        filter.clear();  // A new barrier problem.
      }
      sigma = vl.cwiseQuotient(dl) + vu.cwiseQuotient(du);
      grad_phi = gx - mu * fl.cwiseQuotient(dl) + mu * fu.cwiseQuotient(du);
      rhs << -(grad_phi + a_t * y), -c;
      // Regularization as in W&B section 3.1: delta_w = 0, else 1e-4 or a
      // third of the last one, then times 100 or 8; delta_c = 1e-8 mu^(1/4)
      // once the matrix is numerically singular (the equilibrated matrix's
      // reciprocal condition number at most epsilon). But inertia-free: delta_w
      // is accepted when dx^T (W + Sigma + delta_w I) dx >= 1e-8 dx^T dx, a
      // curvature test in the spirit of Chiang and Zavala (Comput. Optim.
      // Appl. 64:327-354, 2016); where c = 0 it makes dx a descent direction
      // for phi_mu.
      double delta_w = 0.0, delta_c = 0.0;
      for (;;) {
        kkt.diagonal().head(nx) =
            hdiag + sigma + VectorXd::Constant(nx, delta_w);
        kkt.diagonal().tail(m).setConstant(-delta_c);
        // Symmetric equilibration: the barrier's large Sigma_ii no longer
        // dominate the condition number.
        scale = kkt.cwiseAbs().rowwise().maxCoeff().cwiseMax(1e-150);
        scale = scale.cwiseSqrt().cwiseInverse();
        lu.compute(scale.asDiagonal() * kkt * scale.asDiagonal());
        dk = scale.cwiseProduct(lu.solve(scale.cwiseProduct(rhs)));
        const bool regular = dk.allFinite() && lu.rcond() > kEpsilon;
        const auto dx = dk.head(nx);
        if (regular &&
            dx.dot(kkt.topLeftCorner(nx, nx) * dx) >= 1e-8 * dx.squaredNorm()) {
          break;
        }
        if (!regular && delta_c == 0.0 && m > 0) {
          delta_c = 1e-8 * std::pow(mu, 0.25);
          continue;
        }
        delta_w = delta_w > 0      ? delta_w * (delta_last > 0 ? 8.0 : 100.0)
                  : delta_last > 0 ? std::max(1e-20, delta_last / 3.0)
                                   : 1e-4;
        if (delta_w > max_reg) break;
      }
      if (delta_w > max_reg) {
        status = tb::SolveStatus::kDiverged;
        stop = "no regularization up to max_regularization gave a step";
        break;
      }
      if (delta_w > 0) delta_last = delta_w;
      const VectorXd dx = dk.head(nx), dy = dk.tail(m);
      // The bound multipliers' steps (W&B section 2.2); 0 for infinite
      // bounds.
      dvl = (mu * fl - vl.cwiseProduct(dl + dx)).cwiseQuotient(dl);
      dvu = (mu * fu - vu.cwiseProduct(du - dx)).cwiseQuotient(du);
      // Fraction to the boundary: v + a dv >= (1 - tau) v.
      const double tau = std::max(0.99, 1.0 - mu);
      auto max_step = [&](const VectorXd& v, const VectorXd& dv,
                          const VectorXd& finite) {
        double a = 1.0;
        for (int i = 0; i < nx; ++i) {
          if (finite[i] > 0 && dv[i] < 0) a = std::min(a, -tau * v[i] / dv[i]);
        }
        return a;
      };
      alpha = std::min(max_step(dl, dx, fl), max_step(du, -dx, fu));
      alpha_z = std::min(max_step(vl, dvl, fl), max_step(vu, dvu, fu));
      // W&B's filter line search (section 2.3, their constants): theta =
      // ||c||_1 and phi = phi_mu at a trial point must be acceptable to the
      // filter, and either decrease phi by Armijo's rule (eta = 1e-4) when
      // theta is small and dx a descent direction for phi (the switching
      // condition), or decrease theta or phi by a fraction of theta; those
      // steps enter the filter.
      const double theta = c.lpNorm<1>(), phi = barrier(x, f);
      const double slope = grad_phi.dot(dx);
      if (iter == 0) {
        theta_max = 1e4 * std::max(1.0, theta);
        theta_min = 1e-4 * std::max(1.0, theta);
      }
      // A step below roundoff relative to x is taken whole (as Ipopt does).
      const bool tiny =
          (dx.array().abs() <= 1e-14 * (1.0 + x.array().abs())).all();
      bool phi_type = false, accepted = false;
      tb::EvalStatus s = tb::EvalStatus::kOk;
      double ft = 0.0;
      auto acceptable = [&](const VectorXd& step, double a, double armijo_a) {
        xt = x + a * step;
        to_z(xt, &zt);
        s = nlp.EvalF(zt.data(), &ft);
        if (s == tb::EvalStatus::kOk) s = nlp.EvalG(zt.data(), gt.data());
        if (s != tb::EvalStatus::kOk) return false;  // Cut the step.
        residual(xt, gt, &ct);
        const double theta_t = ct.lpNorm<1>(), phi_t = barrier(xt, ft);
        if (tiny) return true;
        if (!(theta_t < theta_max) || std::isnan(phi_t)) return false;
        for (const auto& [theta_f, phi_f] : filter) {
          if (theta_t >= theta_f && phi_t >= phi_f) return false;
        }
        phi_type = theta <= theta_min && slope < 0 &&
                   armijo_a * std::pow(-slope, 2.3) > std::pow(theta, 1.1);
        if (phi_type) return phi_t <= phi + 1e-4 * armijo_a * slope;
        return theta_t <= (1 - 1e-5) * theta || phi_t <= phi - 1e-5 * theta;
      };
      for (int trial = 0; trial < 50 && !accepted; ++trial) {
        if (trial > 0) alpha *= 0.5;
        accepted = acceptable(dx, alpha, alpha);
        if (accepted || s == tb::EvalStatus::kFatal) break;
        if (trial == 0 && s == tb::EvalStatus::kOk) {
          // One second-order correction of the first trial (W&B section
          // 2.4): the same matrix, c replaced by alpha c(x) + c(x_trial).
          rhs.tail(m) = -(alpha * c + ct);
          const VectorXd p =
              scale.cwiseProduct(lu.solve(scale.cwiseProduct(rhs))).head(nx);
          const double a = std::min(max_step(dl, p, fl), max_step(du, -p, fu));
          accepted = acceptable(p, a, alpha);
          if (s == tb::EvalStatus::kFatal) break;
        }
      }
      if (!accepted) {  // An evaluation error if the last trial had one.
        if (!failed(s)) {
          status = tb::SolveStatus::kDiverged;
          stop = "the line search failed (there is no restoration phase)";
        }
        break;
      }
      if (!phi_type) {
        filter.emplace_back((1 - 1e-5) * theta, phi - 1e-5 * theta);
      }
      x.swap(xt), z.swap(zt), g.swap(gt), f = ft;
      y += alpha * dy;
      // Each v kept within a factor 1e10 of mu / d (W&B section 2.2).
      distances();
      vl = (vl + alpha_z * dvl).cwiseMax(mu / 1e10 * fl.cwiseQuotient(dl));
      vl = vl.cwiseMin(1e10 * mu * fl.cwiseQuotient(dl));
      vu = (vu + alpha_z * dvu).cwiseMax(mu / 1e10 * fu.cwiseQuotient(du));
      vu = vu.cwiseMin(1e10 * mu * fu.cwiseQuotient(du));
      ok = !derivatives();
    }
    result->status = status;
    result->native_message = stop;
    result->iterations = iter;
    result->objective = f;
    result->z.assign(z.data(), z.data() + n);
    // Multipliers in kkt.h's convention, which is this method's (and
    // Ipopt's): grad f + J^T y - v_L + v_U = 0, so lambda = y (on a slack's
    // row y = v_U - v_L of the slack: >= 0 at g_u, <= 0 at g_l). A fixed
    // variable gets 0: the host recomputes those from stationarity.
    auto& mult = result->multipliers;
    mult.constraints.assign(y.data(), y.data() + m);
    mult.lower.assign(n, 0.0);
    mult.upper.assign(n, 0.0);
    for (int j = 0; j < n; ++j) {
      if (col[j] >= 0) mult.lower[j] = vl[col[j]], mult.upper[j] = vu[col[j]];
    }
  }

 private:
  tb::Options options_;
};

}  // namespace

TRAJBENCH_PLUGIN(ExampleInteriorPoint);
