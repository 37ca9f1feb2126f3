// Acrobot swing-up: OptimTraj demo/acrobot (MAIN.m, acrobotDynamics.m,
// autoGen_acrobotDynamics.m); problems/README.md, entry 14.
//
// States (q1, q2, q1', q2'): absolute link angles from hanging down, and
// rates. Control u: elbow torque, |u| <= 20. Point masses m1 (elbow) and m2
// (wrist), l1 = l2 = 0.5, g = 9.81, no friction. M(q) q'' = f(q, q', u):
//   M11 = -(m1 + m2) l1^2 - m2 l1 l2 cos(q1 - q2)
//   M12 = -m2 l2 (l1 cos(q1 - q2) + l2)
//   M21 = -m2 l1 l2 cos(q1 - q2),  M22 = -m2 l2^2
//   f1 = m2 l1 l2 sin(q1 - q2)(q2'^2 - q1'^2) + g (m1 + m2) l1 sin q1
//        + g m2 l2 sin q2
//   f2 = -m2 l1 l2 sin(q1 - q2) q1'^2 + g m2 l2 sin q2 - u
// x(0) = 0, x(2) = (pi, pi, 0, 0), T = 2 fixed, |q_i| <= 2 pi,
// J = int_0^2 u^2 dt.
// Reference COMPUTED. problems/README.md: J ~ 34.93 +- 0.01 (Richardson from
// separated Hermite-Simpson at N = 20/40/80: 34.67115, 34.87434, 34.91827),
// a local optimum from the source's key-frame guess; refined here to the
// mesh limit 34.9188 (see Info()).
#ifndef TRAJBENCH_PROBLEMS_ACROBOT_SWINGUP_H_
#define TRAJBENCH_PROBLEMS_ACROBOT_SWINGUP_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class AcrobotSwingup {
 public:
  static constexpr int kStates = 4;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "acrobot-swingup";
    m.version = "1.0";
    m.description = "acrobot swing-up, min int u^2, T = 2 (OptimTraj)";
    m.options = {
        {"m1", OptionType::kDouble, "1", "elbow point mass, kg", {}},
        {"m2", OptionType::kDouble, "1", "wrist point mass, kg", {}},
        {"l1", OptionType::kDouble, "0.5", "first link length, m", {}},
        {"l2", OptionType::kDouble, "0.5", "second link length, m", {}},
        {"gravity", OptionType::kDouble, "9.81", "g, m/s^2", {}},
        {"max_torque", OptionType::kDouble, "20", "|u| bound, N m", {}},
        {"duration", OptionType::kDouble, "2", "T, s", {}},
    };
    return m;
  }

  explicit AcrobotSwingup(const Options& p)
      : m1_(p.GetDouble("m1")),
        m2_(p.GetDouble("m2")),
        l1_(p.GetDouble("l1")),
        l2_(p.GetDouble("l2")),
        g_(p.GetDouble("gravity")),
        u_max_(p.GetDouble("max_torque")),
        T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"q1", "q2", "dq1", "dq2"};
    info.state_units = {"rad", "rad", "rad/s", "rad/s"};
    info.control_names = {"u"};
    info.control_units = {"N m"};
    info.final_time = T_;
    info.x_lower = {-2 * M_PI, -2 * M_PI, -kInfinity, -kInfinity};
    info.x_upper = {2 * M_PI, 2 * M_PI, kInfinity, kInfinity};
    info.u_lower = {-u_max_};
    info.u_upper = {u_max_};
    info.x0_lower = info.x0_upper = {0, 0, 0, 0};
    info.xf_lower = info.xf_upper = {M_PI, M_PI, 0, 0};
    // N = 160: at N = 80 Ipopt from the key frames reaches another local
    // optimum (63.370); see the reference below.
    info.default_intervals = 160;
    // The source's key frames at t = (0, 0.5, 1.5, 2.0) of T = 2.
    info.guess_times = {0.0, 0.25, 0.75, 1.0};
    info.guess_states = {0,         0,    0, 0,  //
                         -M_PI / 2, 0,    0, 0,  //
                         M_PI / 2,  M_PI, 0, 0,  //
                         M_PI,      M_PI, 0, 0};
    info.guess_controls = {0, 0, 0, 0};
    const bool defaults = m1_ == 1 && m2_ == 1 && l1_ == 0.5 && l2_ == 0.5 &&
                          g_ == 9.81 && u_max_ == 20 && T_ == 2;
    if (defaults) {
      info.has_reference = true;
      // problems/README.md gives 34.93 +- 0.01, a Richardson estimate from N =
      // 20, 40, 80, which are not yet in the asymptotic range (differences
      // 0.203, 0.044, then 4e-4 from 80 to 160). Reproduced here: 34.67115 (N =
      // 20), 34.87434 (N = 40); refined: 34.91780, 34.91847, 34.91868, 34.91874
      // at N = 100, 120, 160, 200 (same local optimum from the key frames;
      // at N = 80 Ipopt from the key frames reaches another one, 63.370), so
      // the mesh limit is 34.9188, 0.011 below 34.93.
      info.reference.objective = 34.9188;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source =
          "computed: separated Hermite-Simpson + Ipopt from the key frames, "
          "N = 100-200 -> 34.9178-34.91874, h^4 extrapolation 34.91879 "
          "(problems/README.md s.14 quotes 34.93 +- 0.01 from N = 20/40/80)";
      info.reference.tolerance = 1e-5;
    }
    return info;
  }

  template <class S>
  Vec<S, 4> Dynamics(const S&, const Vec<S, 4>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    const S c12 = cos(x(0) - x(1)), s12 = sin(x(0) - x(1));
    const S m11 = -(m1_ + m2_) * l1_ * l1_ - m2_ * l1_ * l2_ * c12;
    const S m12 = -m2_ * l2_ * (l1_ * c12 + l2_);
    const S m21 = -m2_ * l1_ * l2_ * c12;
    const double m22 = -m2_ * l2_ * l2_;
    const S f1 = m2_ * l1_ * l2_ * s12 * (x(3) * x(3) - x(2) * x(2)) +
                 g_ * (m1_ + m2_) * l1_ * sin(x(0)) +
                 g_ * m2_ * l2_ * sin(x(1));
    const S f2 = -m2_ * l1_ * l2_ * s12 * x(2) * x(2) +
                 g_ * m2_ * l2_ * sin(x(1)) - u(0);
    // Cramer's rule; det = m2 l1^2 l2^2 (m1 + m2 sin^2(q1 - q2)) > 0.
    const S det = m11 * m22 - m12 * m21;
    const S dd1 = (f1 * m22 - m12 * f2) / det;
    const S dd2 = (m11 * f2 - m21 * f1) / det;
    return Vec<S, 4>(x(2), x(3), dd1, dd2);
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 4>&, const Vec<S, 1>& u) const {
    return u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 4>& x) const {
    (void)x;
    return S(0.0);
  }

 private:
  double m1_, m2_, l1_, l2_, g_, u_max_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_ACROBOT_SWINGUP_H_
