// Direct transcription (Betts 2010, section 4.6; Kelly 2017 for the
// trapezoidal rule): states and controls at every knot, and per interval the
// defect of a one-step rule, with h = t_{k+1} - t_k and f_k = f(t_k, x_k, u_k):
//
//   euler-forward   x_{k+1} - x_k - h f_k                        = 0
//   euler-backward  x_{k+1} - x_k - h f_{k+1}                    = 0
//   trapezoid       x_{k+1} - x_k - h/2 (f_k + f_{k+1})          = 0
//   midpoint        x_{k+1} - x_k - h f((x_k + x_{k+1})/2, (u_k + u_{k+1})/2,
//                                       t_k + h/2)               = 0
//
// with the running cost integrated by the matching quadrature (left and
// right rectangle, trapezoid, midpoint). Path constraints and bounds hold
// at the knots. Each rule returns the interpolant its discretization
// implies (README.md in this folder).
#include "collocation_nlp.h"
#include "trajbench/plugin.h"
#include "trajbench/stage_view.h"

namespace trajbench {
namespace {

using collocation::Layout;

enum class Rule { kEulerForward, kEulerBackward, kTrapezoid, kMidpoint };

Rule ParseRule(const std::string& s) {
  if (s == "euler-forward") return Rule::kEulerForward;
  if (s == "euler-backward") return Rule::kEulerBackward;
  if (s == "midpoint") return Rule::kMidpoint;
  return Rule::kTrapezoid;
}

Layout RuleLayout(const Grid& grid, Rule rule, bool path) {
  const int N = grid.intervals(), K = N + 1;
  Layout l;
  l.num_points = K;
  l.point_tau = grid.tau;
  // Knot sites (0..K-1); the midpoint rule adds its midpoint sites after.
  for (int k = 0; k < K; ++k) {
    collocation::Site s;
    s.tau = grid.tau[k];
    s.p0 = k;
    s.path = path;
    l.sites.push_back(s);
  }
  l.num_blocks = N;
  for (int k = 0; k < N; ++k) {
    const double dt = grid.tau[k + 1] - grid.tau[k];
    l.state_terms.push_back({k, k + 1, 1.0});
    l.state_terms.push_back({k, k, -1.0});
    switch (rule) {
      case Rule::kEulerForward:
        l.sites[k].quad += dt;
        l.rate_terms.push_back({k, k, -dt});
        break;
      case Rule::kEulerBackward:
        l.sites[k + 1].quad += dt;
        l.rate_terms.push_back({k, k + 1, -dt});
        break;
      case Rule::kTrapezoid:
        l.sites[k].quad += dt / 2;
        l.sites[k + 1].quad += dt / 2;
        l.rate_terms.push_back({k, k, -dt / 2});
        l.rate_terms.push_back({k, k + 1, -dt / 2});
        break;
      case Rule::kMidpoint: {
        collocation::Site s;
        s.tau = 0.5 * (grid.tau[k] + grid.tau[k + 1]);
        s.p0 = k;
        s.a0 = 0.5;
        s.p1 = k + 1;
        s.a1 = 0.5;
        s.quad = dt;
        l.rate_terms.push_back({k, static_cast<int>(l.sites.size()), -dt});
        l.sites.push_back(s);
        break;
      }
    }
  }
  return l;
}

class DirectTranscription final : public TranscriptionBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "direct-transcription";
    m.version = "1.0";
    m.description =
        "states and controls at the knots, one-step defects (Euler forward "
        "and backward, trapezoid, midpoint); exact sparse Hessian";
    m.capabilities = kSupportsPathConstraints | kSupportsBounds |
                     kProvidesHessian | kSupportsFreeFinalTime;
    m.options = {
        {"rule",
         OptionType::kString,
         "trapezoid",
         "the one-step rule of the defects",
         {"euler-forward", "euler-backward", "trapezoid", "midpoint"}}};
    return m;
  }
  explicit DirectTranscription(const Options& o)
      : rule_(ParseRule(o.GetString("rule"))) {}

 protected:
  std::unique_ptr<TranscribedNlp> DoTranscribe(
      const Problem& problem, const Grid& grid,
      const Trajectory& guess) override {
    Layout layout = RuleLayout(grid, rule_, problem.info().num_path > 0);
    const int N = grid.intervals();
    std::vector<int> knots;
    for (int k = 0; k <= N; ++k) knots.push_back(k);
    std::vector<double> tau = grid.tau;
    const Rule rule = rule_;
    auto builder = [knots, tau, N, rule](const Problem& p, const double* z,
                                         double t0, double span,
                                         Trajectory* out, std::string* error) {
      const bool xdot = rule == Rule::kTrapezoid;
      EvalStatus s =
          collocation::FillKnots(p, z, t0, span, tau, knots, xdot, out, error);
      if (s != EvalStatus::kOk) return s;
      auto at = [&](double tau_value) { return t0 + tau_value * span; };
      switch (rule) {
        case Rule::kEulerForward:
          // Linear states whose slope on [t_k, t_{k+1}) is f_k, held controls.
          out->state_interpolation = StateInterpolation::kLinear;
          out->control_interpolation = ControlInterpolation::kZeroOrderHold;
          for (int k = 0; k < N; ++k)
            out->constraint_times.push_back(at(tau[k]));
          break;
        case Rule::kEulerBackward:
          // The same, owned by the right end: slope f_{k+1} on (t_k, t_{k+1}].
          out->state_interpolation = StateInterpolation::kLinear;
          out->control_interpolation = ControlInterpolation::kZeroOrderHold;
          out->left_limits = true;
          for (int k = 0; k < N; ++k)
            out->constraint_times.push_back(at(tau[k + 1]));
          break;
        case Rule::kTrapezoid:
          // The quadratic through x_k, x_{k+1} with slope f_k: its slope at
          // t_{k+1} is f_{k+1} exactly when the defect vanishes.
          out->state_interpolation = StateInterpolation::kQuadratic;
          out->control_interpolation = ControlInterpolation::kLinear;
          out->left_limits = true;
          for (int k = 0; k < N; ++k)
            out->constraint_times.push_back(at(tau[k + 1]));
          break;
        case Rule::kMidpoint:
          out->state_interpolation = StateInterpolation::kLinear;
          out->control_interpolation = ControlInterpolation::kLinear;
          for (int k = 0; k < N; ++k) {
            out->constraint_times.push_back(at(0.5 * (tau[k] + tau[k + 1])));
          }
          break;
      }
      return EvalStatus::kOk;
    };
    // Stage k: knot k (x_k, u_k); a defect block goes to its interval's
    // first knot, the path rows to their knot.
    const ProblemInfo& info = problem.info();
    const std::vector<int> stages =
        PointMajorStages(layout.num_points, info.nx() + info.nu(), 1,
                         info.free_final_time ? 1 : 0);
    return WithStages(std::make_unique<collocation::CollocationNlp>(
                          problem, std::move(layout), guess, builder),
                      stages);
  }

 private:
  Rule rule_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::DirectTranscription);
