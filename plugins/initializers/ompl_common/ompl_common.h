// What the two OMPL initializers share: the problem's planning view as OMPL
// sees it (validity from the obstacle constraints, the goal region), seeding
// and logging, and the filling of a trajectory's controls by least-squares
// inverse dynamics. Internal to plugins/initializers/.
#ifndef TRAJBENCH_PLUGINS_INITIALIZERS_OMPL_COMMON_H_
#define TRAJBENCH_PLUGINS_INITIALIZERS_OMPL_COMMON_H_

#include <ompl/base/PlannerStatus.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/ProblemDefinition.h>

#include <chrono>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "trajbench/initializer.h"
#include "trajbench/options.h"
#include "trajbench/problem.h"
#include "trajbench/trajectory.h"

namespace trajbench::ompl_init {

// "OMPL 1.5.2": the version compiled against (Debian's config.h leaves
// OMPL_VERSION empty; the numeric macros are set).
std::string OmplVersion();

// The planning view of `problem`, or an exception saying the problem has
// none (so the initializer fails with that reason).
const PlanningView& RequireView(const ProblemInfo& info,
                                const std::string& plugin);

// Seeds OMPL's random number generators (ompl::RNG::setSeed: the seed of the
// seeds of every RNG created afterwards; a worker process runs one cell, so
// every planner and simplifier of the run draws from it) and silences its
// informational log. Call before creating any OMPL object.
void SeedAndQuiet(int seed);

// Obstacle clearance of the full state x (nx) at t_0 with zero controls:
// min over the planning view's obstacles of -c_j (signed distance). Throws
// if the path constraints cannot be evaluated.
class Clearance {
 public:
  explicit Clearance(const Problem& problem);
  double operator()(const double* x) const;
  // The index of the constraint that gave the last minimum.
  int last_obstacle() const { return last_; }

 private:
  const Problem& problem_;
  std::vector<double> u0_;
  mutable std::vector<double> c_;
  mutable int last_ = -1;
};

// Fills g->u at every knot by least-squares inverse dynamics:
//   u_k = argmin over u in [u_lower, u_upper] of |f(t_k, x_k, u) - x'_k|^2,
// with x'_k the central difference of the knot states (one-sided at the
// ends), by projected Gauss-Newton from the projection of 0 (20 steps at
// most). For dynamics linear in u (double integrators) this is the exact
// inverse; for the kinematic car it recovers speed and steering.
void InverseDynamicsControls(const Problem& problem, Trajectory* g);

// The options both planners share, as read and checked once.
struct Budget {
  std::string plugin;   // For messages.
  std::string planner;  // OMPL planner name.
  double time = 0;
  long iterations = 0;
  int seed = 0;
  double clearance = 0;
  bool optimize = false;
  static Budget From(const Options& o, const std::string& plugin);
};

// Seeds OMPL, runs the planner of `ss` (geometric or control SimpleSetup,
// set up) within the budget, and reports planning_time_s, planner_checks,
// stopped_by, planner_status and exact. Throws with the reason when there
// is no solution, exact or approximate. Returns whether it is exact.
template <class Setup>
bool Solve(Setup& ss, const Budget& b, InitializerReport* report);

// The names of a planner table (a map from name to factory), in order: the
// choices of the `planner` option.
template <class Table>
std::vector<std::string> PlannerNames(const Table& table) {
  std::vector<std::string> names;
  for (const auto& entry : table) names.push_back(entry.first);
  return names;
}

// When a planner stops: after `time` seconds; after `iterations` checks of
// the condition (planners check once per iteration; 0: no limit); and,
// unless `optimize`, at the first exact solution (planners that publish it
// during the search: RRTConnect, RRT, PRM... SST publishes only at the end,
// so it runs to a limit). A planner that stops on iterations or on its
// first solution is deterministic for a seed; one stopped by time is not.
ompl::base::PlannerTerminationCondition Termination(
    const ompl::base::ProblemDefinitionPtr& pdef, double time, long iterations,
    bool optimize, std::shared_ptr<long> checks);

// The options both planners take: planner, budget, determinism, clearance.
std::vector<OptionSpec> BudgetOptions(const char* planner,
                                      std::vector<std::string> planners,
                                      const char* time, const char* iterations,
                                      const char* clearance);

// Distance from x to the view's goal over its goal components.
double GoalDistance(const PlanningView& view, const double* x);

template <class Setup>
bool Solve(Setup& ss, const Budget& b, InitializerReport* report) {
  namespace ob = ompl::base;
  const auto start = std::chrono::steady_clock::now();
  auto checks = std::make_shared<long>(0);
  ob::PlannerStatus status = ss.solve(Termination(
      ss.getProblemDefinition(), b.time, b.iterations, b.optimize, checks));
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
          .count();
  report->Figure("planning_time_s", seconds);
  report->Figure("planner_checks", static_cast<double>(*checks));
  report->Note("stopped_by", b.iterations > 0 && *checks > b.iterations
                                 ? "iterations"
                             : seconds >= b.time ? "time"
                                                 : "solution");
  report->Note("planner_status", status.asString());
  if (status != ob::PlannerStatus::EXACT_SOLUTION &&
      status != ob::PlannerStatus::APPROXIMATE_SOLUTION) {
    throw std::runtime_error(b.planner + " found no path in " +
                             std::to_string(seconds) + " s (" +
                             status.asString() + ")");
  }
  const bool exact = status == ob::PlannerStatus::EXACT_SOLUTION;
  report->Figure("exact", exact);
  return exact;
}

}  // namespace trajbench::ompl_init

#endif  // TRAJBENCH_PLUGINS_INITIALIZERS_OMPL_COMMON_H_
