// Goddard rocket, COPS 3.0 problem 10 (MadNLP/COPSBenchmark.jl
// ext/COPSBenchmarkJuMP/rocket.jl): problems/README.md, entry 7.
//
// States h (altitude), v (velocity), m (mass); control T (thrust). With
// h0 = v0 = m0 = g0 = 1, Tc = 3.5, hc = 500, vc = 620, mc = 0.6 and
// c = 0.5 sqrt(g0 h0), mf = mc m0, Dc = 0.5 vc m0 / g0, Tmax = Tc m0 g0:
//   D(h, v) = Dc v^2 exp(-hc (h - h0) / h0), g(h) = g0 (h0 / h)^2,
//   h' = v, v' = (T - D - m g) / m, m' = -T / c,
//   h >= 1, v >= 0, mf <= m <= m0, 0 <= T <= Tmax,
//   h(0) = 1, v(0) = 0, m(0) = 1, m(tf) = mf, tf free (>= 0).
// Maximize h(tf), i.e. J = -h(tf) (Mayer).
// Reference VERIFIED-SRC: h(tf) = 1.01283 at nh = 400 (COPS, trapezoidal
// rule, uniform step): a value of that discretization, quoted to 6 digits;
// the continuous optimum is ~1.0128 (UNVERIFIED beyond these digits).
// Bang-singular-bang thrust; the drag exp(-500 (h - 1)) is stiff in h.
#ifndef TRAJBENCH_PROBLEMS_GODDARD_ROCKET_H_
#define TRAJBENCH_PROBLEMS_GODDARD_ROCKET_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

class GoddardRocket {
 public:
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "goddard-rocket";
    m.version = "1.0";
    m.description = "Goddard rocket (COPS 3.0 #10), max h(tf), free tf";
    m.options = {
        {"Tc", OptionType::kDouble, "3.5", "thrust factor", {}},
        {"hc", OptionType::kDouble, "500", "drag scale height factor", {}},
        {"vc", OptionType::kDouble, "620", "drag factor", {}},
        {"mc", OptionType::kDouble, "0.6", "final mass fraction", {}},
    };
    return m;
  }

  explicit GoddardRocket(const Options& p)
      : Tc_(p.GetDouble("Tc")),
        hc_(p.GetDouble("hc")),
        vc_(p.GetDouble("vc")),
        mc_(p.GetDouble("mc")) {
    c_ = 0.5 * std::sqrt(kG0 * kH0);
    mf_ = mc_ * kM0;
    Dc_ = 0.5 * vc_ * kM0 / kG0;
    Tmax_ = Tc_ * kM0 * kG0;
  }

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"h", "v", "m"};
    info.state_units = {"-", "-", "-"};
    info.control_names = {"T"};
    info.control_units = {"-"};
    info.free_final_time = true;
    info.final_time = 1.0;  // COPS: step = 1/nh.
    info.final_time_min = 0.0;
    info.final_time_max = kInfinity;
    info.x_lower = {kH0, 0.0, mf_};
    info.x_upper = {kInfinity, kInfinity, kM0};
    info.u_lower = {0.0};
    info.u_upper = {Tmax_};
    info.x0_lower = info.x0_upper = {kH0, kV0, kM0};
    info.xf_lower = {kH0, 0.0, mf_};
    info.xf_upper = {kInfinity, kInfinity, mf_};
    info.default_intervals = 100;
    // COPS guess: h = 1, v = tau (1 - tau), m linear m0 -> mf, T = Tmax/2.
    const int frames = 11;
    for (int i = 0; i < frames; ++i) {
      const double tau = static_cast<double>(i) / (frames - 1);
      info.guess_times.push_back(tau);
      info.guess_states.insert(info.guess_states.end(),
                               {1.0, tau * (1 - tau), kM0 + (mf_ - kM0) * tau});
      info.guess_controls.push_back(Tmax_ / 2);
    }
    if (Tc_ == 3.5 && hc_ == 500 && vc_ == 620 && mc_ == 0.6) {
      info.has_reference = true;
      info.reference.objective = -1.01283;
      info.reference.kind = ReferenceKind::kVerifiedSource;
      info.reference.source =
          "COPS 3.0 rocket, trapezoidal, nh = 400: h(tf) = 1.01283 "
          "(COPSBenchmark.jl test/runtests.jl; problems/README.md s.7)";
      // A trapezoidal value at nh = 400, quoted to 6 digits; the source's
      // own test checks it at rtol 1e-4 (this project's trapezoid at
      // nh = 400: 1.0128366; Hermite-Simpson: 1.01284 +- 3e-6).
      info.reference.tolerance = 1e-4;
    }
    return info;
  }

  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    using std::exp;
    const S& h = x(0);
    const S& v = x(1);
    const S& m = x(2);
    const S drag = Dc_ * v * v * exp(-hc_ * (h - kH0) / kH0);
    const S r = kH0 / h;
    const S g = kG0 * r * r;
    return Vec<S, 3>(v, (u(0) - drag - m * g) / m, -u(0) / c_);
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 3>& x) const {
    return -x(0);
  }

 private:
  static constexpr double kH0 = 1, kV0 = 0, kM0 = 1, kG0 = 1;
  double Tc_, hc_, vc_, mc_;
  double c_, mf_, Dc_, Tmax_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_GODDARD_ROCKET_H_
