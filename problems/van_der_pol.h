// Van der Pol oscillator, Bocop / control-toolbox variant: CTDirect.jl
// test/problems/vanderpol.jl; problems/README.md, entry 6a.
//
//   x1' = x2, x2' = eps w (1 - x1^2) x2 - w^2 x1 + u, w = eps = 1,
//   t in [0, 2] fixed, x(0) = (1, 0), x(2) free, u unbounded,
//   J = 1/2 int_0^2 (x1^2 + x2^2 + u^2) dt.
//
// Reference COMPUTED (problems/README.md): J* = 1.0478069 (separated Hermite-
// Simpson: 1.0478078 at N = 20, 1.0478070 at N = 40, 1.04780691 at N = 80);
// CTDirect's 1.047921 is a coarse-grid value (rtol 1e-2 in its test).
#ifndef TRAJBENCH_PROBLEMS_VAN_DER_POL_H_
#define TRAJBENCH_PROBLEMS_VAN_DER_POL_H_

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class VanDerPol {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "van-der-pol";
    m.version = "1.0";
    m.description =
        "Van der Pol, min 1/2 int (x1^2 + x2^2 + u^2), T = 2 (Bocop)";
    m.options = {
        {"omega", OptionType::kDouble, "1", "w", {}},
        {"epsilon", OptionType::kDouble, "1", "eps", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "2",
         .description = "T, seconds",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit VanDerPol(const Options& p)
      : w_(p.GetDouble("omega")),
        eps_(p.GetDouble("epsilon")),
        T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x1", "x2"};
    info.state_units = {"-", "1/s"};
    info.control_names = {"u"};
    info.control_units = {"1/s^2"};
    info.final_time = T_;
    info.x_lower = {-kInfinity, -kInfinity};
    info.x_upper = {kInfinity, kInfinity};
    info.u_lower = {-kInfinity};
    info.u_upper = {kInfinity};
    info.x0_lower = info.x0_upper = {1.0, 0.0};
    info.xf_lower = {-kInfinity, -kInfinity};
    info.xf_upper = {kInfinity, kInfinity};
    info.default_intervals = 40;
    // Default guess: CTDirect's init=(), believed to be 0.1 for every
    // variable (problems/README.md: UNVERIFIED).
    info.guess_times = {0.0, 1.0};
    info.guess_states = {0.1, 0.1, 0.1, 0.1};
    info.guess_controls = {0.1, 0.1};
    if (w_ == 1.0 && eps_ == 1.0 && T_ == 2.0) {
      info.has_reference = true;
      info.reference.objective = 1.0478069;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source =
          "separated Hermite-Simpson, N = 20/40/80 -> 1.0478078/1.0478070/"
          "1.04780691 (problems/README.md 6a; CTDirect 1.047921, coarse)";
      // Quoted to 8 digits (+-5e-8); this project's mesh limit,
      // 1.0478069082 (N = 320), is 8e-9 from it.
      info.reference.tolerance = 5e-8;
    }
    return info;
  }

  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return Vec<S, 2>(
        x(1), eps_ * w_ * (1.0 - x(0) * x(0)) * x(1) - w_ * w_ * x(0) + u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return 0.5 * (x(0) * x(0) + x(1) * x(1) + u(0) * u(0));
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 2>& x) const {
    (void)x;
    return S(0.0);
  }

 private:
  double w_, eps_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_VAN_DER_POL_H_
