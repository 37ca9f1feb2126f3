// ompl-geometric: an initial guess from one of OMPL's geometric planners in
// the problem's configuration space (its PlanningView).
//
// 1. Plan from the configuration of x(t_0) (BoundaryGuess) to the view's
//    goal (its components that are configuration components; every
//    configuration component must have one), with states valid when their
//    obstacle clearance is at least `clearance` (metres), within `time`
//    seconds. By default the planner stops at its first exact solution, so a
//    seed fixes the guess; `optimize=true` lets an anytime planner (RRTstar,
//    BITstar, ...) use the whole budget, and the guess then depends on the
//    machine's speed too.
// 2. Simplify the path (OMPL's PathSimplifier: reduceVertices and
//    shortcutPath, a fixed number of passes, deterministic for a seed).
// 3. Time-parameterize it over the horizon by arc length with the
//    minimum-jerk profile s(tau) = L (10 tau^3 - 15 tau^4 + 6 tau^5), tau =
//    (t - t_0) / (t_f - t_0): it starts and ends at rest, as the obstacle
//    problems do. A free final time uses the problem's guess of t_f.
// 4. Fill the state at the knots: configuration components from the path;
//    their rate components (PlanningView::config_rate) from the central
//    difference of the path samples (zero at both ends, where s' = 0); a
//    heading component (PlanningView::heading) from the path's direction,
//    unwrapped and started at the direction of the first segment; every
//    other component from the problem's default guess.
// 5. Fill the controls by least-squares inverse dynamics
//    (ompl_init::InverseDynamicsControls): exact for double integrators,
//    speed and steering for the car; zero where f does not depend on u.
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/geometric/PathGeometric.h>
#include <ompl/geometric/PathSimplifier.h>
#include <ompl/geometric/SimpleSetup.h>
#include <ompl/geometric/planners/est/BiEST.h>
#include <ompl/geometric/planners/est/EST.h>
#include <ompl/geometric/planners/fmt/FMT.h>
#include <ompl/geometric/planners/informedtrees/BITstar.h>
#include <ompl/geometric/planners/kpiece/BKPIECE1.h>
#include <ompl/geometric/planners/kpiece/KPIECE1.h>
#include <ompl/geometric/planners/prm/LazyPRM.h>
#include <ompl/geometric/planners/prm/PRM.h>
#include <ompl/geometric/planners/prm/PRMstar.h>
#include <ompl/geometric/planners/rrt/InformedRRTstar.h>
#include <ompl/geometric/planners/rrt/RRT.h>
#include <ompl/geometric/planners/rrt/RRTConnect.h>
#include <ompl/geometric/planners/rrt/RRTstar.h>
#include <ompl/geometric/planners/sst/SST.h>

#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

#include "fmt/format.h"
#include "fmt/ranges.h"
#include "ompl_common.h"
#include "trajbench/plugin.h"

namespace trajbench {
namespace {

namespace ob = ompl::base;
namespace og = ompl::geometric;

using PlannerFactory =
    std::function<ob::PlannerPtr(const ob::SpaceInformationPtr&)>;

const std::map<std::string, PlannerFactory>& Planners() {
  static const std::map<std::string, PlannerFactory> planners = {
      {"RRTConnect",
       [](auto si) { return std::make_shared<og::RRTConnect>(si); }},
      {"RRT", [](auto si) { return std::make_shared<og::RRT>(si); }},
      {"RRTstar", [](auto si) { return std::make_shared<og::RRTstar>(si); }},
      {"InformedRRTstar",
       [](auto si) { return std::make_shared<og::InformedRRTstar>(si); }},
      {"PRM", [](auto si) { return std::make_shared<og::PRM>(si); }},
      {"PRMstar", [](auto si) { return std::make_shared<og::PRMstar>(si); }},
      {"LazyPRM", [](auto si) { return std::make_shared<og::LazyPRM>(si); }},
      {"BITstar", [](auto si) { return std::make_shared<og::BITstar>(si); }},
      {"FMT", [](auto si) { return std::make_shared<og::FMT>(si); }},
      {"KPIECE1", [](auto si) { return std::make_shared<og::KPIECE1>(si); }},
      {"BKPIECE1", [](auto si) { return std::make_shared<og::BKPIECE1>(si); }},
      {"EST", [](auto si) { return std::make_shared<og::EST>(si); }},
      {"BiEST", [](auto si) { return std::make_shared<og::BiEST>(si); }},
      {"SST", [](auto si) { return std::make_shared<og::SST>(si); }},
  };
  return planners;
}

class OmplGeometric final : public InitializerBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "ompl-geometric";
    m.version = "1.0";
    m.backend_version = ompl_init::OmplVersion();
    m.description =
        "an OMPL geometric planner's path in the configuration space, "
        "time-parameterized, with inverse-dynamics controls";
    m.options = {
        {.name = "resolution",
         .type = OptionType::kDouble,
         .default_value = "0.005",
         .description =
             "motion validation resolution, fraction of the space's extent",
         .minimum = 0,
         .maximum = 1,
         .minimum_open = true,
         .maximum_open = true},
    };
    for (OptionSpec& o : ompl_init::BudgetOptions(
             "RRTConnect", ompl_init::PlannerNames(Planners()), "2", "0",
             "0.1")) {
      m.options.push_back(std::move(o));
    }
    return m;
  }

  explicit OmplGeometric(const Options& o)
      : budget_(ompl_init::Budget::From(o, "ompl-geometric")),
        resolution_(o.GetDouble("resolution")) {}

 protected:
  Trajectory DoInitialize(const Problem& problem, const Grid& grid,
                          InitializerReport* report) override {
    const ProblemInfo& info = problem.info();
    const PlanningView& view = ompl_init::RequireView(info, "ompl-geometric");
    const int nx = info.nx();
    const int k = static_cast<int>(view.config.size());
    ompl_init::SeedAndQuiet(budget_.seed);
    report->Figure("seed", budget_.seed);
    report->Note("planner", budget_.planner);

    // The goal of every configuration component.
    std::vector<double> goal(k);
    for (int c = 0; c < k; ++c) {
      auto it = std::find(view.goal_index.begin(), view.goal_index.end(),
                          view.config[c]);
      if (it == view.goal_index.end()) {
        throw std::runtime_error("the planning view's goal does not fix " +
                                 info.state_names[view.config[c]]);
      }
      goal[c] = view.goal[it - view.goal_index.begin()];
    }
    std::vector<double> x0, xf;
    BoundaryGuess(info, &x0, &xf);

    auto space = std::make_shared<ob::RealVectorStateSpace>(k);
    ob::RealVectorBounds bounds(k);
    for (int c = 0; c < k; ++c) {
      bounds.setLow(c, view.state_lower[view.config[c]]);
      bounds.setHigh(c, view.state_upper[view.config[c]]);
    }
    space->setBounds(bounds);
    og::SimpleSetup ss(space);
    ompl_init::Clearance clearance(problem);
    std::vector<double> full = x0;
    auto config_clearance = [&](const double* q) {
      for (int c = 0; c < k; ++c) full[view.config[c]] = q[c];
      return clearance(full.data());
    };
    ss.setStateValidityChecker([&](const ob::State* s) {
      const auto* q = s->as<ob::RealVectorStateSpace::StateType>()->values;
      return space->satisfiesBounds(s) &&
             config_clearance(q) >= budget_.clearance;
    });
    ss.getSpaceInformation()->setStateValidityCheckingResolution(resolution_);

    // A query that cannot be solved is refused before planning, with why.
    std::vector<double> q0(k);
    for (int c = 0; c < k; ++c) q0[c] = x0[view.config[c]];
    for (auto [q, what] : {std::pair{&q0, "start"}, std::pair{&goal, "goal"}}) {
      const double d = config_clearance(q->data());
      if (d < budget_.clearance) {
        throw std::runtime_error(fmt::format(
            "the {} configuration ({}) is in collision: clearance {:.4g} m "
            "< {:.4g} m (path constraint {})",
            what, fmt::join(*q, ", "), d, budget_.clearance,
            clearance.last_obstacle()));
      }
    }
    ob::ScopedState<> start(space), target(space);
    for (int c = 0; c < k; ++c) {
      start[c] = q0[c];
      target[c] = goal[c];
    }
    ss.setStartAndGoalStates(start, target, view.goal_tolerance);
    ss.setPlanner(Planners().at(budget_.planner)(ss.getSpaceInformation()));
    ss.setup();

    ompl_init::Solve(ss, budget_, report);
    og::PathGeometric path = ss.getSolutionPath();
    report->Figure("planned_vertices", path.getStateCount());
    og::PathSimplifier simplifier(ss.getSpaceInformation());
    for (int pass = 0; pass < 3; ++pass) {
      simplifier.reduceVertices(path);
      simplifier.shortcutPath(path);
    }
    report->Figure("path_vertices", path.getStateCount());
    report->Figure("path_length", path.length());

    // Vertices and cumulative arc length.
    const int m = static_cast<int>(path.getStateCount());
    std::vector<std::vector<double>> v(m, std::vector<double>(k));
    std::vector<double> arc(m, 0.0);
    for (int i = 0; i < m; ++i) {
      const auto* q =
          path.getState(i)->as<ob::RealVectorStateSpace::StateType>()->values;
      for (int c = 0; c < k; ++c) v[i][c] = q[c];
      if (i > 0) {
        double d2 = 0;
        for (int c = 0; c < k; ++c) d2 += std::pow(v[i][c] - v[i - 1][c], 2);
        arc[i] = arc[i - 1] + std::sqrt(d2);
      }
    }
    const double L = arc.back();

    Trajectory g =
        DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
    const int K = g.num_knots();
    const double t0 = g.t.front(), T = g.t.back() - t0;
    std::vector<int> segment(K, 0);
    for (int j = 0; j < K; ++j) {
      const double tau = (g.t[j] - t0) / T;
      const double s = L * tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
      int i = 0;
      while (i + 2 < m && arc[i + 1] < s) ++i;
      segment[j] = i;
      const double len = arc[i + 1] - arc[i];
      const double w = len > 0 ? std::clamp((s - arc[i]) / len, 0.0, 1.0) : 0;
      for (int c = 0; c < k; ++c) {
        g.x[j * nx + view.config[c]] = (1 - w) * v[i][c] + w * v[i + 1][c];
      }
    }
    for (int c = 0; c < k; ++c) {
      const int r = view.config_rate[c];
      if (r < 0) continue;
      const int q = view.config[c];
      for (int j = 0; j < K; ++j) {
        g.x[j * nx + r] =
            (j == 0 || j == K - 1)
                ? 0.0
                : (g.x[(j + 1) * nx + q] - g.x[(j - 1) * nx + q]) /
                      (g.t[j + 1] - g.t[j - 1]);
      }
    }
    if (view.heading >= 0) {
      double previous = 0;
      for (int j = 0; j < K; ++j) {
        const int i = segment[j];
        double h = std::atan2(v[i + 1][1] - v[i][1], v[i + 1][0] - v[i][0]);
        if (j > 0) h = previous + std::remainder(h - previous, 2 * M_PI);
        g.x[j * nx + view.heading] = previous = h;
      }
    }
    ompl_init::InverseDynamicsControls(problem, &g);
    return g;
  }

 private:
  ompl_init::Budget budget_;
  double resolution_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::OmplGeometric);
