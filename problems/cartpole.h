// Cart-pole swing-up, minimum force squared: Kelly 2017, cart-pole section;
// problems/README.md, entry 12 (parameters of Kelly's paper script).
//
// States (x, q, x', q'): cart position, pole angle from hanging down, and
// their rates. Control u: horizontal force on the cart, |u| <= u_max.
// x(0) = 0, x(T) = (d, pi, 0, 0), T = 2 s, J = int_0^T u^2 dt.
#ifndef TRAJBENCH_PROBLEMS_CARTPOLE_H_
#define TRAJBENCH_PROBLEMS_CARTPOLE_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class Cartpole {
 public:
  static constexpr int kStates = 4;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "cartpole";
    m.version = "1.0";
    m.description = "cart-pole swing-up, minimum int u^2 (Kelly 2017)";
    m.options = {
        {"m_cart", OptionType::kDouble, "1.0", "cart mass m1, kg", {}},
        {"m_pole", OptionType::kDouble, "0.3", "pole tip mass m2, kg", {}},
        {"length", OptionType::kDouble, "0.5", "pole length l, m", {}},
        {"gravity", OptionType::kDouble, "9.81", "g, m/s^2", {}},
        {"distance", OptionType::kDouble, "1.0", "d: x(T) = d, m", {}},
        {"max_force", OptionType::kDouble, "20", "|u| bound, N", {}},
        {"duration", OptionType::kDouble, "2", "T, s", {}},
    };
    return m;
  }

  explicit Cartpole(const Options& p)
      : m1_(p.GetDouble("m_cart")),
        m2_(p.GetDouble("m_pole")),
        l_(p.GetDouble("length")),
        g_(p.GetDouble("gravity")),
        d_(p.GetDouble("distance")),
        u_max_(p.GetDouble("max_force")),
        T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"x", "q", "dx", "dq"};
    info.state_units = {"m", "rad", "m/s", "rad/s"};
    info.control_names = {"u"};
    info.control_units = {"N"};
    info.final_time = T_;
    info.x_lower = {-2 * d_, -2 * M_PI, -kInfinity, -kInfinity};
    info.x_upper = {2 * d_, 2 * M_PI, kInfinity, kInfinity};
    info.u_lower = {-u_max_};
    info.u_upper = {u_max_};
    info.x0_lower = info.x0_upper = {0, 0, 0, 0};
    info.xf_lower = info.xf_upper = {d_, M_PI, 0, 0};
    info.default_intervals = 50;
    const bool defaults = m1_ == 1.0 && m2_ == 0.3 && l_ == 0.5 && g_ == 9.81 &&
                          d_ == 1.0 && u_max_ == 20 && T_ == 2;
    if (defaults) {
      info.has_reference = true;
      // The local optimum reached from the straight-line guess; the best
      // known one (57.9448, from perturbed guesses) is another branch.
      info.reference.objective = 58.807667;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source =
          "separated Hermite-Simpson + Ipopt, N = 200-400, linear guess "
          "(problems/README.md s.12)";
      info.reference.tolerance = 1e-6;
    }
    return info;
  }

  template <class S>
  Vec<S, 4> Dynamics(const S&, const Vec<S, 4>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    // Kelly 2017 / OptimTraj autoGen_cartPoleDynamics.m.
    const S s = sin(x(1)), c = cos(x(1));
    const S dq2 = x(3) * x(3);
    const S ddx = (l_ * m2_ * s * dq2 + u(0) + m2_ * g_ * c * s) /
                  (m1_ + m2_ * (1.0 - c * c));
    const S ddq = -(l_ * m2_ * c * s * dq2 + u(0) * c + (m1_ + m2_) * g_ * s) /
                  (l_ * m1_ + l_ * m2_ * (1.0 - c * c));
    return Vec<S, 4>(x(2), x(3), ddx, ddq);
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
  double m1_, m2_, l_, g_, d_, u_max_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_CARTPOLE_H_
