// What the shooting transcriptions share besides the integrator: options,
// and the trajectory of the integrator's own steps.
#ifndef TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_SHOOTING_COMMON_H_
#define TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_SHOOTING_COMMON_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "integrator.h"
#include "trajbench/options.h"
#include "trajbench/problem.h"

namespace trajbench::shooting {

inline std::vector<OptionSpec> ShootingOptions() {
  return {
      {"integrator", OptionType::kString, "rk4",
       "one-step method of the simulation", MethodNames()},
      {.name = "substeps",
       .type = OptionType::kInt,
       .default_value = "1",
       .description = "integrator steps per mesh interval",
       .minimum = 1},
      {"newton_tolerance",
       OptionType::kDouble,
       "1e-12",
       "implicit steps: ||k - f|| <= tol (1 + ||k||)",
       {}},
      {"newton_max_iterations",
       OptionType::kInt,
       "25",
       "implicit steps: Newton iterations before the step fails",
       {}},
  };
}

struct ShootingConfig {
  Method method;
  int substeps;
  double newton_tolerance;
  int newton_max_iterations;
  explicit ShootingConfig(const Options& o)
      : method(ParseMethod(o.GetString("integrator"))),
        substeps(o.GetInt("substeps")),
        newton_tolerance(o.GetDouble("newton_tolerance")),
        newton_max_iterations(o.GetInt("newton_max_iterations")) {}
};

// Appends one segment's steps (all but its end) to a trajectory whose
// controls are linear from ua to ub over the segment.
// Adds a point Hessian P ((w + 1) x (w + 1), column-major, over (x, u, t)
// at t = t_0 + tau (t_f - t_0)) into `block`, whose first w rows and
// columns are the point's (x, u) and whose row and column `it` is t_f:
// dt/dt_f = tau, so the t row and column enter scaled by tau.
inline void ScatterPointHessian(const double* p, int w, int it, double tau,
                                Eigen::MatrixXd* block) {
  const int nb = w + 1;
  Eigen::Map<const Eigen::MatrixXd> P(p, nb, nb);
  for (int a = 0; a < nb; ++a) {
    const int qa = a < w ? a : it;
    const double fa = a < w ? 1.0 : tau;
    for (int b = 0; b < nb; ++b) {
      const int qb = b < w ? b : it;
      const double fb = b < w ? 1.0 : tau;
      (*block)(qa, qb) += fa * fb * P(a, b);
    }
  }
}

inline void AppendSegment(const SegmentOutput& seg, const double* ua,
                          const double* ub, Trajectory* tr) {
  const int nu = tr->nu;
  const size_t M = seg.times.size() - 1;
  for (size_t j = 0; j < M; ++j) {
    const double theta = static_cast<double>(j) / M;
    tr->t.push_back(seg.times[j]);
    tr->x.insert(tr->x.end(), seg.states[j].data(),
                 seg.states[j].data() + tr->nx);
    for (int i = 0; i < nu; ++i)
      tr->u.push_back((1 - theta) * ua[i] + theta * ub[i]);
  }
}

// Sets the interpolants of the integrator's steps and x' = f at the knots:
// cubic Hermite for the methods of order >= 2, linear (the Euler polygon)
// otherwise. The dynamics hold by integration: there are no constraint
// times of the dynamics (the harness judges continuity at the joints by
// its continuity_gap, and the whole by resim_error).
inline EvalStatus FinishStepTrajectory(const Problem& problem, Method method,
                                       Trajectory* tr, std::string* error) {
  const int nx = tr->nx, nu = tr->nu;
  tr->control_interpolation = ControlInterpolation::kLinear;
  const bool high =
      method == Method::kRk4 || method == Method::kImplicitMidpoint;
  tr->state_interpolation =
      high ? StateInterpolation::kCubicHermite : StateInterpolation::kLinear;
  tr->left_limits = method == Method::kEulerBackward;
  if (!high) return EvalStatus::kOk;
  tr->xdot.resize(tr->x.size());
  for (int k = 0; k < tr->num_knots(); ++k) {
    EvalStatus s = problem.Dynamics(tr->t[k], &tr->x[k * nx], &tr->u[k * nu],
                                    &tr->xdot[k * nx], nullptr);
    if (s != EvalStatus::kOk) {
      *error = problem.last_error();
      return s;
    }
  }
  return EvalStatus::kOk;
}

// The trajectory of a shooting method at a point: every segment k simulated
// from start(k, end of segment k - 1) with the controls control(k) ->
// control(k + 1); the final knot's state is start(N, end of the last
// segment). Multiple shooting starts each segment at its variable x_k;
// single shooting continues from the previous end.
template <class Start, class Control>
EvalStatus StepTrajectory(const Problem& problem, const ShootingConfig& config,
                          const std::vector<double>& tau, double t0,
                          double span, Start start, Control control,
                          Trajectory* out, std::string* error) {
  const ProblemInfo& info = problem.info();
  SegmentIntegrator integrator(problem, config.method, config.substeps,
                               config.newton_tolerance,
                               config.newton_max_iterations);
  SegmentOutput seg;
  Trajectory& tr = *out;
  tr = Trajectory{};
  tr.nx = info.nx();
  tr.nu = info.nu();
  const int N = static_cast<int>(tau.size()) - 1;
  Eigen::VectorXd end = Eigen::VectorXd::Zero(tr.nx);
  for (int k = 0; k < N; ++k) {
    EvalStatus s =
        integrator.Integrate(t0, span, tau[k], tau[k + 1], start(k, end),
                             control(k), control(k + 1), false, &seg, error);
    if (s != EvalStatus::kOk) return s;
    AppendSegment(seg, control(k), control(k + 1), &tr);
    end = seg.x;
  }
  const double* final_state = start(N, end);
  tr.t.push_back(t0 + span);
  tr.x.insert(tr.x.end(), final_state, final_state + tr.nx);
  tr.u.insert(tr.u.end(), control(N), control(N) + tr.nu);
  return FinishStepTrajectory(problem, config.method, &tr, error);
}

}  // namespace trajbench::shooting

#endif  // TRAJBENCH_PLUGINS_TRANSCRIPTIONS_COMMON_SHOOTING_COMMON_H_
