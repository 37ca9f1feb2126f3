// ompl-control: a dynamically consistent initial guess from one of OMPL's
// control-based planners, propagating the problem's own dynamics.
//
// State space: every state component within the planning view's sampling
// bounds; control space: every control within the view's control bounds.
// The state propagator integrates x' = f(t_0, x, u) (the obstacle problems
// are autonomous; a time-varying f is frozen at t_0) with classical RK4,
// `substeps` steps per propagation step. The propagation step is the
// horizon's smallest grid spacing h (option `step` overrides it), and
// controls are held for 1 to `max_steps` steps, so on a uniform grid every
// control switch falls on a knot.
//
// The planning state appends the elapsed time to x, bounded by the horizon
// t_f - t_0 (the guess of a free t_f), so that every plan fits in it.
// Valid states lie within the bounds with obstacle clearance at least
// `clearance`; the goal region is the view's (all its components: position
// and, for the double integrators, velocity). By default the planner stops
// at its first exact solution (a seed fixes the guess); `optimize=true`
// uses the whole budget.
//
// Onto the grid: the planned control sequence is applied from x(t_0) again,
// integrated with the same RK4 to every knot time (splitting at control
// switches). Where the plan ends before t_f, the control nearest to zero
// within the bounds continues it (the car stops; a point mass coasts). Either
// way the guess is one solution of the dynamics (up to RK4 at step h /
// substeps) under a piecewise-constant control: the trajectory's controls are
// zero-order holds at the knots, and the harness's re-simulation of the guess
// reproduces its states. The price is the boundary condition at t_f, which
// the transcription then enforces. Reported: planned duration, goal
// distance of the plan's end and of x(t_f) of the guess.
#include <ompl/base/Goal.h>
#include <ompl/base/PlannerTerminationCondition.h>
#include <ompl/base/goals/GoalRegion.h>
#include <ompl/base/spaces/RealVectorStateSpace.h>
#include <ompl/control/PathControl.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/control/planners/est/EST.h>
#include <ompl/control/planners/kpiece/KPIECE1.h>
#include <ompl/control/planners/pdst/PDST.h>
#include <ompl/control/planners/rrt/RRT.h>
#include <ompl/control/planners/sst/SST.h>
#include <ompl/control/spaces/RealVectorControlSpace.h>

#include <algorithm>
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
namespace oc = ompl::control;

using PlannerFactory =
    std::function<ob::PlannerPtr(const oc::SpaceInformationPtr&)>;

const std::map<std::string, PlannerFactory>& Planners() {
  static const std::map<std::string, PlannerFactory> planners = {
      {"SST", [](auto si) { return std::make_shared<oc::SST>(si); }},
      {"RRT", [](auto si) { return std::make_shared<oc::RRT>(si); }},
      {"KPIECE1", [](auto si) { return std::make_shared<oc::KPIECE1>(si); }},
      {"EST", [](auto si) { return std::make_shared<oc::EST>(si); }},
      {"PDST", [](auto si) { return std::make_shared<oc::PDST>(si); }},
  };
  return planners;
}

// The view's goal region as OMPL's: distance over the goal components.
class ViewGoal final : public ob::GoalRegion {
 public:
  ViewGoal(const ob::SpaceInformationPtr& si, const PlanningView& view)
      : ob::GoalRegion(si), view_(view) {
    setThreshold(view.goal_tolerance);
  }
  double distanceGoal(const ob::State* s) const override {
    return ompl_init::GoalDistance(
        view_, s->as<ob::RealVectorStateSpace::StateType>()->values);
  }

 private:
  const PlanningView& view_;
};

class OmplControl final : public InitializerBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "ompl-control";
    m.version = "1.0";
    m.backend_version = ompl_init::OmplVersion();
    m.description =
        "an OMPL control-based planner propagating the problem's dynamics: "
        "a dynamically consistent guess";
    m.options = {
        {.name = "step",
         .type = OptionType::kDouble,
         .default_value = "0",
         .description = "propagation step, s (0: the grid's smallest spacing)",
         .minimum = 0},
        {.name = "max_steps",
         .type = OptionType::kInt,
         .default_value = "10",
         .description = "longest control duration, in propagation steps",
         .minimum = 1},
        {.name = "substeps",
         .type = OptionType::kInt,
         .default_value = "4",
         .description = "RK4 steps per propagation step",
         .minimum = 1},
    };
    for (OptionSpec& o :
         ompl_init::BudgetOptions("SST", ompl_init::PlannerNames(Planners()),
                                  "10", "20000", "0.05")) {
      m.options.push_back(std::move(o));
    }
    return m;
  }

  explicit OmplControl(const Options& o)
      : budget_(ompl_init::Budget::From(o, "ompl-control")),
        step_(o.GetDouble("step")),
        max_steps_(o.GetInt("max_steps")),
        substeps_(o.GetInt("substeps")) {}

 protected:
  Trajectory DoInitialize(const Problem& problem, const Grid& grid,
                          InitializerReport* report) override {
    const ProblemInfo& info = problem.info();
    const PlanningView& view = ompl_init::RequireView(info, "ompl-control");
    const int nx = info.nx(), nu = info.nu();
    ompl_init::SeedAndQuiet(budget_.seed);
    report->Figure("seed", budget_.seed);
    report->Note("planner", budget_.planner);

    Trajectory g =
        DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
    const int K = g.num_knots();
    double h = step_;
    if (h == 0) {
      h = g.t.back() - g.t.front();
      for (int j = 0; j + 1 < K; ++j) h = std::min(h, g.t[j + 1] - g.t[j]);
    }
    report->Figure("propagation_step_s", h);
    std::vector<double> x0, xf;
    BoundaryGuess(info, &x0, &xf);

    // One RK4 step of f(t_0, x, u), allocation-free after the first call.
    std::vector<double> k1(nx), k2(nx), k3(nx), k4(nx), y(nx);
    auto rk4 = [&](double* x, const double* u, double dt) {
      auto f = [&](const double* at, double* out) {
        if (problem.Dynamics(info.initial_time, at, u, out, nullptr) !=
            EvalStatus::kOk) {
          throw std::runtime_error(std::string("propagation: ") +
                                   problem.last_error());
        }
      };
      f(x, k1.data());
      for (int i = 0; i < nx; ++i) y[i] = x[i] + 0.5 * dt * k1[i];
      f(y.data(), k2.data());
      for (int i = 0; i < nx; ++i) y[i] = x[i] + 0.5 * dt * k2[i];
      f(y.data(), k3.data());
      for (int i = 0; i < nx; ++i) y[i] = x[i] + dt * k3[i];
      f(y.data(), k4.data());
      for (int i = 0; i < nx; ++i)
        x[i] += dt / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
    };
    auto integrate = [&](double* x, const double* u, double duration) {
      const int n = std::max(
          1, static_cast<int>(std::ceil(duration / (h / substeps_) - 1e-9)));
      for (int s = 0; s < n; ++s) rk4(x, u, duration / n);
    };

    // The planning state is (x, elapsed time): time bounded by the horizon
    // makes every plan fit in it.
    const double horizon = g.t.back() - g.t.front();
    auto space = std::make_shared<ob::RealVectorStateSpace>(nx + 1);
    ob::RealVectorBounds sb(nx + 1);
    for (int i = 0; i < nx; ++i) {
      sb.setLow(i, view.state_lower[i]);
      sb.setHigh(i, view.state_upper[i]);
    }
    sb.setLow(nx, 0.0);
    sb.setHigh(nx, horizon);
    space->setBounds(sb);
    auto cspace = std::make_shared<oc::RealVectorControlSpace>(space, nu);
    ob::RealVectorBounds cb(nu);
    for (int j = 0; j < nu; ++j) {
      cb.setLow(j, view.control_lower[j]);
      cb.setHigh(j, view.control_upper[j]);
    }
    cspace->setBounds(cb);
    oc::SimpleSetup ss(cspace);
    oc::SpaceInformationPtr si = ss.getSpaceInformation();
    ompl_init::Clearance clearance(problem);
    ss.setStateValidityChecker([&](const ob::State* s) {
      return space->satisfiesBounds(s) &&
             clearance(s->as<ob::RealVectorStateSpace::StateType>()->values) >=
                 budget_.clearance;
    });
    ss.setStatePropagator([&](const ob::State* from, const oc::Control* c,
                              double duration, ob::State* to) {
      const double* u =
          c->as<oc::RealVectorControlSpace::ControlType>()->values;
      double* x = to->as<ob::RealVectorStateSpace::StateType>()->values;
      std::copy_n(from->as<ob::RealVectorStateSpace::StateType>()->values,
                  nx + 1, x);
      integrate(x, u, duration);
      x[nx] += duration;
    });
    si->setPropagationStepSize(h);
    si->setMinMaxControlDuration(1, max_steps_);

    const double start_clearance = clearance(x0.data());
    if (start_clearance < budget_.clearance) {
      throw std::runtime_error(fmt::format(
          "the start state ({}) is in collision: clearance {:.4g} m < {:.4g} "
          "m (path constraint {})",
          fmt::join(x0, ", "), start_clearance, budget_.clearance,
          clearance.last_obstacle()));
    }
    // The goal region's centre, where the view fixes every component it
    // names, must be valid: else no planner can end there.
    {
      std::vector<double> centre = x0;
      for (size_t i = 0; i < view.goal_index.size(); ++i)
        centre[view.goal_index[i]] = view.goal[i];
      const double d = clearance(centre.data());
      if (d < budget_.clearance) {
        throw std::runtime_error(fmt::format(
            "the goal ({}) is in collision: clearance {:.4g} m < {:.4g} m "
            "(path constraint {})",
            fmt::join(view.goal, ", "), d, budget_.clearance,
            clearance.last_obstacle()));
      }
    }
    ob::ScopedState<> start(space);
    for (int i = 0; i < nx; ++i) start[i] = x0[i];
    start[nx] = 0.0;
    ss.setStartState(start);
    ss.setGoal(std::make_shared<ViewGoal>(si, view));
    ss.setPlanner(Planners().at(budget_.planner)(si));
    ss.setup();

    ompl_init::Solve(ss, budget_, report);
    const oc::PathControl& path = ss.getSolutionPath();
    const int m = static_cast<int>(path.getControlCount());
    report->Figure("planned_controls", m);
    std::vector<double> switches = {0.0};  // Relative to t_0.
    std::vector<std::vector<double>> controls;
    for (int i = 0; i < m; ++i) {
      switches.push_back(switches.back() + path.getControlDuration(i));
      const double* u = path.getControl(i)
                            ->as<oc::RealVectorControlSpace::ControlType>()
                            ->values;
      controls.emplace_back(u, u + nu);
    }
    const double planned = switches.back();
    report->Figure("planned_duration_s", planned);
    report->Figure("plan_end_clock_s",
                   path.getState(path.getStateCount() - 1)
                       ->as<ob::RealVectorStateSpace::StateType>()
                       ->values[nx]);
    report->Figure("plan_goal_distance",
                   ompl_init::GoalDistance(
                       view, path.getState(path.getStateCount() - 1)
                                 ->as<ob::RealVectorStateSpace::StateType>()
                                 ->values));

    // Past the plan's end: the control nearest to zero.
    std::vector<double> rest(nu);
    for (int j = 0; j < nu; ++j)
      rest[j] = std::clamp(0.0, info.u_lower[j], info.u_upper[j]);
    auto control_at = [&](double tau) -> const std::vector<double>& {
      auto it = std::upper_bound(switches.begin(), switches.end(), tau);
      const int i = static_cast<int>(it - switches.begin()) - 1;
      return i < m ? controls[std::max(i, 0)] : rest;
    };
    std::vector<double> x = x0;
    double tau = 0;
    const double t0 = g.t.front();
    for (int k = 0; k < K; ++k) {
      const double target = g.t[k] - t0;
      while (tau < target - 1e-12) {
        auto next =
            std::upper_bound(switches.begin(), switches.end(), tau + 1e-12);
        const double until =
            next == switches.end() ? target : std::min(target, *next);
        integrate(x.data(), control_at(tau).data(), until - tau);
        tau = until;
      }
      std::copy(x.begin(), x.end(), g.x.begin() + k * nx);
      const std::vector<double>& u = control_at(tau + 1e-12);
      std::copy(u.begin(), u.end(), g.u.begin() + k * nu);
    }
    report->Figure("guess_goal_distance",
                   ompl_init::GoalDistance(view, &g.x[(K - 1) * nx]));
    g.control_interpolation = ControlInterpolation::kZeroOrderHold;
    return g;
  }

 private:
  ompl_init::Budget budget_;
  double step_;
  int max_steps_;
  int substeps_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::OmplControl);
