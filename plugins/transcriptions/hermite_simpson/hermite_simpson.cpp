// Hermite-Simpson direct collocation (Kelly 2017, section 4.2; Betts 2010,
// section 4.6.5; Hargraves and Paris 1987), in two forms
// (option form): separated (here, on the collocation engine) and compressed
// (compressed_nlp.h: the midpoint state eliminated).
//
// Separated form.
// Variables: the state and control at every knot and at every interval
// midpoint, z = (x_0, u_0, x_c0, u_c0, x_1, u_1, ..., x_N, u_N) (then t_f if
// free): 2N + 1 points, interleaved so that the Jacobian is banded. Per
// interval k, with h = t_{k+1} - t_k and f_p = f(t_p, x_p, u_p):
//
//   Simpson defect  x_{k+1} - x_k - h/6 (f_k + 4 f_c + f_{k+1}) = 0,
//   midpoint        x_c - (x_k + x_{k+1})/2 - h/8 (f_k - f_{k+1}) = 0,
//
// the second being the midpoint of the cubic Hermite interpolant
// (Hargraves and Paris 1987). Path constraints and bounds hold at every
// point; the running cost is integrated by Simpson's rule. Derivatives,
// sparsity and the free final time come from the collocation engine
// (../common/collocation_nlp.h). The trajectory is the cubic Hermite
// interpolant of the knots with x'_k = f_k and the quadratic control through
// u_k, u_c, u_{k+1}; the dynamics are imposed at the midpoints (at the knots
// the cubic meets f by construction).
#include "collocation_nlp.h"
#include "compressed_nlp.h"
#include "trajbench/plugin.h"
#include "trajbench/stage_view.h"

namespace trajbench {
namespace {

using collocation::Layout;

Layout SeparatedLayout(const Grid& grid, bool path) {
  const int N = grid.intervals();
  Layout l;
  l.num_points = 2 * N + 1;
  l.point_tau.resize(l.num_points);
  for (int k = 0; k < N; ++k) {
    l.point_tau[2 * k] = grid.tau[k];
    l.point_tau[2 * k + 1] = 0.5 * (grid.tau[k] + grid.tau[k + 1]);
  }
  l.point_tau[2 * N] = grid.tau[N];
  for (int p = 0; p < l.num_points; ++p) {
    collocation::Site s;
    s.tau = l.point_tau[p];
    s.p0 = p;
    s.path = path;
    l.sites.push_back(s);
  }
  l.num_blocks = 2 * N;
  for (int k = 0; k < N; ++k) {
    const int a = 2 * k, c = 2 * k + 1, b = 2 * k + 2;
    const double dt = grid.tau[k + 1] - grid.tau[k];
    // Simpson quadrature of the running cost.
    l.sites[a].quad += dt / 6;
    l.sites[c].quad += 4 * dt / 6;
    l.sites[b].quad += dt / 6;
    const int d = 2 * k, m = 2 * k + 1;
    l.state_terms.push_back({d, b, 1.0});
    l.state_terms.push_back({d, a, -1.0});
    l.rate_terms.push_back({d, a, -dt / 6});
    l.rate_terms.push_back({d, c, -4 * dt / 6});
    l.rate_terms.push_back({d, b, -dt / 6});
    l.state_terms.push_back({m, c, 1.0});
    l.state_terms.push_back({m, a, -0.5});
    l.state_terms.push_back({m, b, -0.5});
    l.rate_terms.push_back({m, a, -dt / 8});
    l.rate_terms.push_back({m, b, dt / 8});
  }
  return l;
}

class HermiteSimpson final : public TranscriptionBase {
 public:
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "hermite-simpson";
    m.version = "1.2";
    m.description =
        "Hermite-Simpson collocation, separated or compressed form (Kelly "
        "2017 s.4.2); cubic Hermite state, quadratic control; exact sparse "
        "Hessian";
    m.capabilities = kSupportsPathConstraints | kSupportsBounds |
                     kProvidesHessian | kSupportsFreeFinalTime;
    m.options = {{"form",
                  OptionType::kString,
                  "separated",
                  "separated: midpoint states are variables with their own "
                  "rows; compressed: x_c = (x_k + x_k+1)/2 + h/8 (f_k - "
                  "f_k+1) substituted",
                  {"separated", "compressed"}}};
    return m;
  }
  explicit HermiteSimpson(const Options& o)
      : compressed_(o.GetString("form") == "compressed") {}

 protected:
  std::unique_ptr<TranscribedNlp> DoTranscribe(
      const Problem& problem, const Grid& grid,
      const Trajectory& guess) override {
    if (compressed_) {
      // Stage k < N: (x_k, u_k, u_ck); stage N: (x_N, u_N).
      const ProblemInfo& info = problem.info();
      const int nx = info.nx(), nu = info.nu(), N = grid.intervals();
      std::vector<int> stages;
      for (int k = 0; k < N; ++k) stages.insert(stages.end(), nx + 2 * nu, k);
      stages.insert(stages.end(), nx + nu, N);
      if (info.free_final_time) stages.push_back(-1);
      return WithStages(std::make_unique<hermite_simpson::CompressedNlp>(
                            problem, grid, guess),
                        stages);
    }
    Layout layout = SeparatedLayout(grid, problem.info().num_path > 0);
    const int N = grid.intervals();
    std::vector<int> knots;
    for (int k = 0; k <= N; ++k) knots.push_back(2 * k);
    std::vector<double> tau = layout.point_tau;
    auto builder = [knots, tau, N](const Problem& p, const double* z, double t0,
                                   double span, Trajectory* out,
                                   std::string* error) {
      EvalStatus s =
          collocation::FillKnots(p, z, t0, span, tau, knots, true, out, error);
      if (s != EvalStatus::kOk) return s;
      const int nx = p.info().nx(), nu = p.info().nu(), w = nx + nu;
      out->state_interpolation = StateInterpolation::kCubicHermite;
      out->control_interpolation = ControlInterpolation::kQuadraticMidpoint;
      out->u_mid.resize(N * nu);
      for (int k = 0; k < N; ++k) {
        const double* uc = z + (2 * k + 1) * w + nx;
        std::copy(uc, uc + nu, &out->u_mid[k * nu]);
        out->constraint_times.push_back(t0 + tau[2 * k + 1] * span);
      }
      return EvalStatus::kOk;
    };
    // Stage k: knot k and the midpoint after it (points 2k, 2k + 1); the
    // last stage is knot N alone.
    const ProblemInfo& info = problem.info();
    const std::vector<int> stages =
        PointMajorStages(layout.num_points, info.nx() + info.nu(), 2,
                         info.free_final_time ? 1 : 0);
    return WithStages(std::make_unique<collocation::CollocationNlp>(
                          problem, std::move(layout), guess, builder),
                      stages);
  }

 private:
  bool compressed_;
};

}  // namespace
}  // namespace trajbench

TRAJBENCH_PLUGIN(trajbench::HermiteSimpson);
