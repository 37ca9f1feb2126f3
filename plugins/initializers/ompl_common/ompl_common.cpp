#include "ompl_common.h"

#include <ompl/config.h>
#include <ompl/util/Console.h>
#include <ompl/util/RandomNumbers.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace trajbench::ompl_init {

std::string OmplVersion() {
  return "OMPL " + std::to_string(OMPL_MAJOR_VERSION) + "." +
         std::to_string(OMPL_MINOR_VERSION) + "." +
         std::to_string(OMPL_PATCH_VERSION);
}

const PlanningView& RequireView(const ProblemInfo& info,
                                const std::string& plugin) {
  if (info.planning.empty()) {
    throw std::runtime_error("problem '" + info.name +
                             "' has no planning view (ProblemInfo::planning), "
                             "which " +
                             plugin + " needs");
  }
  return info.planning;
}

void SeedAndQuiet(int seed) {
  ompl::msg::setLogLevel(ompl::msg::LOG_WARN);
  // OMPL refuses seed 0 ("must be positive"): map the cell's seed s >= 0
  // onto s + 1, recorded as such by the callers.
  ompl::RNG::setSeed(static_cast<std::uint_fast32_t>(seed) + 1);
}

Clearance::Clearance(const Problem& problem)
    : problem_(problem),
      u0_(problem.info().nu(), 0.0),
      c_(problem.info().num_path) {}

double Clearance::operator()(const double* x) const {
  const ProblemInfo& info = problem_.info();
  if (problem_.PathConstraints(info.initial_time, x, u0_.data(), c_.data(),
                               nullptr) != EvalStatus::kOk) {
    throw std::runtime_error(std::string("obstacle constraints failed: ") +
                             problem_.last_error());
  }
  double d = std::numeric_limits<double>::infinity();
  for (int j : info.planning.obstacles) {
    if (-c_[j] < d) {
      d = -c_[j];
      last_ = j;
    }
  }
  return d;
}

void InverseDynamicsControls(const Problem& problem, Trajectory* g) {
  const ProblemInfo& info = problem.info();
  const int nx = info.nx(), nu = info.nu(), nz = info.nz(), K = g->num_knots();
  if (nu == 0) return;
  Eigen::VectorXd f(nx), r(nx), xdot(nx), u(nu), lo(nu), hi(nu);
  Eigen::MatrixXd jac(nx, nz);  // Row-major in memory: filled below.
  std::vector<double> jbuf(nx * nz);
  for (int j = 0; j < nu; ++j) {
    lo(j) = info.u_lower[j];
    hi(j) = info.u_upper[j];
  }
  for (int k = 0; k < K; ++k) {
    const int a = std::max(k - 1, 0), b = std::min(k + 1, K - 1);
    const double* xk = &g->x[k * nx];
    for (int i = 0; i < nx; ++i) {
      xdot(i) = (g->x[b * nx + i] - g->x[a * nx + i]) / (g->t[b] - g->t[a]);
    }
    u = Eigen::VectorXd::Zero(nu).cwiseMax(lo).cwiseMin(hi);
    for (int it = 0; it < 20; ++it) {
      if (problem.Dynamics(g->t[k], xk, u.data(), f.data(), jbuf.data()) !=
          EvalStatus::kOk) {
        throw std::runtime_error(std::string("inverse dynamics: ") +
                                 problem.last_error());
      }
      for (int i = 0; i < nx; ++i)
        for (int j = 0; j < nz; ++j) jac(i, j) = jbuf[i * nz + j];
      const Eigen::MatrixXd B = jac.middleCols(nx, nu);
      r = f - xdot;
      // Levenberg-regularized Gauss-Newton step, then projection onto the
      // bounds: the minimizer of the linearized residual near u.
      Eigen::MatrixXd H = B.transpose() * B;
      H.diagonal().array() += 1e-9 * (1.0 + H.diagonal().maxCoeff());
      const Eigen::VectorXd step = H.ldlt().solve(-B.transpose() * r);
      const Eigen::VectorXd next = (u + step).cwiseMax(lo).cwiseMin(hi);
      const double moved = (next - u).lpNorm<Eigen::Infinity>();
      u = next;
      if (!(moved > 1e-12 * (1.0 + u.lpNorm<Eigen::Infinity>()))) break;
    }
    for (int j = 0; j < nu; ++j) g->u[k * nu + j] = u(j);
  }
}

ompl::base::PlannerTerminationCondition Termination(
    const ompl::base::ProblemDefinitionPtr& pdef, double time, long iterations,
    bool optimize, std::shared_ptr<long> checks) {
  namespace ob = ompl::base;
  ob::PlannerTerminationCondition ptc([checks, iterations] {
    return ++*checks > iterations && iterations > 0;
  });
  ptc = ob::plannerOrTerminationCondition(
      ptc, ob::timedPlannerTerminationCondition(time));
  if (!optimize) {
    ptc = ob::plannerOrTerminationCondition(
        ptc, ob::exactSolnPlannerTerminationCondition(pdef));
  }
  return ptc;
}

Budget Budget::From(const Options& o, const std::string& plugin) {
  Budget b;
  b.plugin = plugin;
  b.planner = o.GetString("planner");
  b.time = o.GetDouble("time");
  b.iterations = o.GetInt("iterations");
  b.seed = o.GetInt("seed");
  b.clearance = o.GetDouble("clearance");
  b.optimize = o.GetBool("optimize");
  return b;  // Each option's interval is declared in BudgetOptions().
}

std::vector<OptionSpec> BudgetOptions(const char* planner,
                                      std::vector<std::string> planners,
                                      const char* time, const char* iterations,
                                      const char* clearance) {
  return {
      {"planner", OptionType::kString, planner, "OMPL planner",
       std::move(planners)},
      {"clearance",
       OptionType::kDouble,
       clearance,
       "least clearance of a valid state from the obstacle constraints "
       "(which include the problem's margin), m",
       {}},
      {.name = "time",
       .type = OptionType::kDouble,
       .default_value = time,
       .description = "planning budget, s",
       .minimum = 0,
       .minimum_open = true},
      {.name = "iterations",
       .type = OptionType::kInt,
       .default_value = iterations,
       .description =
           "planning budget in planner iterations (0: none); deterministic",
       .minimum = 0},
      {.name = "seed",
       .type = OptionType::kInt,
       .default_value = "0",
       .description = "seed of OMPL's RNG (cell's seed)",
       .minimum = 0},
      {"optimize",
       OptionType::kBool,
       "false",
       "use the whole budget instead of stopping at the first exact "
       "solution",
       {}},
  };
}

double GoalDistance(const PlanningView& view, const double* x) {
  double s = 0;
  for (size_t i = 0; i < view.goal_index.size(); ++i) {
    const double d = x[view.goal_index[i]] - view.goal[i];
    s += d * d;
  }
  return std::sqrt(s);
}

}  // namespace trajbench::ompl_init
