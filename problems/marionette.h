// A marionette: Newton's second law for a planar chain of point masses on
// stiff springs, driven by its handle (the puppet string), the case for
// implicit simulation, G_i = M x''_i - F(x_i, u_i) = 0 solved for x_i at
// every step (backward Euler; Hairer and Wanner, vol. II):
// problems/README.md, entry A3.
//
// n = 10 masses m = 0.05 kg hanging from a handle; consecutive masses (and
// the handle and the first mass) joined by springs of rest length
// l0 = 0.1 m, stiffness k = 500 N/m, damping c = 0.05 N s/m along each
// spring; gravity 9.81 m/s^2. For the spring from a to b, d = p_b - p_a,
// L = |d|, e = d / L:  F_b = -k (L - l0) e - c ((v_b - v_a) . e) e = -F_a.
// State (q_h, p_1..p_n, v_1..v_n): 2 + 2n + 2n = 42 for n = 10; control
// u = q_h' (handle velocity), |u_i| <= 2 m/s; p_i' = v_i,
// v_i' = F_i / m + (0, -g).
// Start at rest hanging straight down from the handle at the origin, in
// static equilibrium (computed here: the spring above mass i carries
// (n - i + 1) m g). Goal at T = 2 s: the lowest mass at (0.4, -1.0), every
// mass at rest, as costs:
//   J = int_0^T |u|^2 dt + w |p_n(T) - p_goal|^2 + w_v sum |v_i(T)|^2,
// w = 1e3, w_v = 10. The stiffest modes have periods of a few hundredths of
// a second (at N = 50, h = 0.04 s, forward Euler and RK4 are unstable,
// backward Euler is not).
// The number of masses is a compile-time size (the SDK's AD is fixed-size):
// Marionette<10> is `marionette`; k, c and T are parameters.
// Reference: COMPUTED by this project, the Hermite-Simpson NLP value at
// N = 50 (uniform), Ipopt tol 1e-10, straight-line guess: J = 0.0292283917
// (30 iterations; defects 5e-12). It belongs to that grid, like a COPS
// value: N = 100 gives 0.0289942842 (-0.8%), so the continuous optimum is
// not resolved at N = 50; tolerance 1e-6 relative, for N = 50.
// Hessians: by springs (PointHessian, TerminalHessian below), not by dense
// nested AD over all 45 entries of z (Vec<AD2, 45> alone is 760 KB of
// stack, and every operation costs 45^2). With them the NLP evaluations
// of a Hermite-Simpson + Ipopt solve at N = 50 take 0.18 s of its 21 s;
// the rest is Ipopt's factorizations of the KKT matrix, whose point blocks
// the transcription takes as dense 44 x 44.
#ifndef TRAJBENCH_PROBLEMS_MARIONETTE_H_
#define TRAJBENCH_PROBLEMS_MARIONETTE_H_

#include <array>
#include <cmath>
#include <string>

#include "trajbench/problem_model.h"

namespace trajbench::problems {

template <int kMasses>
class Marionette {
 public:
  static constexpr int kStates = 2 + 4 * kMasses;
  static constexpr int kControls = 2;

  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "marionette";
    m.version = "1.0";
    m.description = "a chain of " + std::to_string(kMasses) +
                    " masses on stiff springs driven by its handle";
    m.options = {
        {.name = "k",
         .type = OptionType::kDouble,
         .default_value = "500",
         .description = "spring stiffness, N/m",
         .minimum = 0,
         .minimum_open = true},
        {"c", OptionType::kDouble, "0.05", "spring damping, N s/m", {}},
        {.name = "duration",
         .type = OptionType::kDouble,
         .default_value = "2",
         .description = "T, s",
         .minimum = 0,
         .minimum_open = true},
    };
    return m;
  }

  explicit Marionette(const Options& p)
      : k_(p.GetDouble("k")),
        c_(p.GetDouble("c")),
        T_(p.GetDouble("duration")) {}

  ProblemInfo Info() const {
    ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"qhx", "qhy"};
    // Appended, not "p" + std::to_string(i): GCC 12 warns falsely
    // (-Wrestrict, GCC bug 105329) on that operator+ when inlined here.
    auto name = [](char kind, int i, char axis) {
      std::string n(1, kind);
      n += std::to_string(i);
      n += axis;
      return n;
    };
    for (char kind : {'p', 'v'}) {
      for (int i = 1; i <= kMasses; ++i) {
        info.state_names.push_back(name(kind, i, 'x'));
        info.state_names.push_back(name(kind, i, 'y'));
      }
    }
    info.state_units.assign(2 + 2 * kMasses, "m");
    info.state_units.resize(kStates, "m/s");
    info.control_names = {"ux", "uy"};
    info.control_units = {"m/s", "m/s"};
    info.final_time = T_;
    info.x_lower.assign(kStates, -kInfinity);
    info.x_upper.assign(kStates, kInfinity);
    info.u_lower.assign(2, -kMaxSpeed);
    info.u_upper.assign(2, kMaxSpeed);
    // Static equilibrium below the handle at the origin, at rest.
    std::vector<double> x0(kStates, 0.0);
    double y = 0;
    for (int i = 1; i <= kMasses; ++i) {
      y -= kRest + (kMasses - i + 1) * kMass * kGravity / k_;
      x0[2 * i + 1] = y;
    }
    info.x0_lower = info.x0_upper = x0;
    info.xf_lower.assign(kStates, -kInfinity);
    info.xf_upper.assign(kStates, kInfinity);
    info.default_intervals = 50;
    // Default guess: the straight line, i.e. hanging still (x(T) is free).
    if (kMasses == 10 && k_ == 500 && c_ == 0.05 && T_ == 2) {
      info.has_reference = true;
      info.reference.objective = kReference;
      info.reference.kind = ReferenceKind::kComputed;
      info.reference.source = kSource;
      info.reference.tolerance = kTolerance;
    }
    return info;
  }

  template <class S>
  Vec<S, kStates> Dynamics(const S&, const Vec<S, kStates>& x,
                           const Vec<S, 2>& u) const {
    Vec<S, kStates> f;
    f(0) = u(0);
    f(1) = u(1);
    for (int i = 0; i < 2 * kMasses; ++i) f(2 + i) = x(2 + 2 * kMasses + i);
    for (int i = 0; i < kMasses; ++i) {
      f(kV + 2 * i) = S(0.0);
      f(kV + 2 * i + 1) = S(-kGravity);
    }
    const double inv_m = 1.0 / kMass;
    for (int j = 0; j < kMasses; ++j) {
      // Spring j from a (handle, or mass j - 1) to b = mass j (0-based).
      const int pb = 2 + 2 * j, vb = kV + 2 * j;
      Vec<S, 8> y;
      y << (j == 0 ? x(0) : x(pb - 2)), (j == 0 ? x(1) : x(pb - 1)), x(pb),
          x(pb + 1), (j == 0 ? u(0) : x(vb - 2)), (j == 0 ? u(1) : x(vb - 1)),
          x(vb), x(vb + 1);
      const Vec<S, 2> force = SpringForce(y);
      f(vb) += force(0) * inv_m;
      f(vb + 1) += force(1) * inv_m;
      if (j > 0) {  // Newton's third law: -F_b on mass j - 1.
        f(vb - 2) -= force(0) * inv_m;
        f(vb - 1) -= force(1) * inv_m;
      }
    }
    return f;
  }

  // The point Hessian by springs (problem_model.h's hook): mu^T f is linear
  // but for the spring forces, each a function of the 8 coordinates of its
  // ends (p_a, p_b, v_a, v_b), so the Hessian is a sum of 8 x 8 blocks, and
  // w L = w |u|^2 adds 2 w on u's diagonal. Per point: kMasses nested AD
  // evaluations of size 8 instead of one of size 2 + 4 kMasses + 3.
  template <class H>
  void PointHessian(H& h, const double* mu, double w, const double*) const {
    const double inv_m = 1.0 / kMass;
    for (int j = 0; j < kMasses; ++j) {
      const int pb = 2 + 2 * j, vb = kV + 2 * j;
      // F_b enters b's acceleration with weight mu_b / m, and a's (unless
      // a is the handle) with -mu_a / m.
      const double gx = mu[vb] - (j > 0 ? mu[vb - 2] : 0.0);
      const double gy = mu[vb + 1] - (j > 0 ? mu[vb - 1] : 0.0);
      if (gx == 0.0 && gy == 0.0) continue;
      const std::array<int, 8> index = {
          j == 0 ? 0 : pb - 2,       j == 0 ? 1 : pb - 1,           pb, pb + 1,
          j == 0 ? kStates : vb - 2, j == 0 ? kStates + 1 : vb - 1, vb, vb + 1};
      h.Add(index, [&](const auto& y) {
        const Vec<ScalarOf<decltype(y)>, 2> force = SpringForce(y);
        return ScalarOf<decltype(y)>((gx * inv_m) * force(0) +
                                     (gy * inv_m) * force(1));
      });
    }
    if (w != 0.0) {
      h.Add(std::array<int, 2>{kStates, kStates + 1}, [&](const auto& y) {
        return ScalarOf<decltype(y)>(w * (y(0) * y(0) + y(1) * y(1)));
      });
    }
  }

  // The terminal cost is a sum of squares: one term per coordinate.
  template <class H>
  void TerminalHessian(H& h, double w) const {
    const int pn = 2 * kMasses;
    h.Add(std::array<int, 2>{pn, pn + 1}, [&](const auto& y) {
      using S = ScalarOf<decltype(y)>;
      const S ex = y(0) - kGoalX, ey = y(1) - kGoalY;
      return S((w * kW) * (ex * ex + ey * ey));
    });
    for (int i = 0; i < 2 * kMasses; ++i) {
      h.Add(std::array<int, 1>{kV + i}, [&](const auto& y) {
        return ScalarOf<decltype(y)>((w * kWv) * (y(0) * y(0)));
      });
    }
  }

  template <class S>
  S RunningCost(const S&, const Vec<S, kStates>&, const Vec<S, 2>& u) const {
    return u(0) * u(0) + u(1) * u(1);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, kStates>& x) const {
    const int pn = 2 * kMasses;  // p_n = x(pn), x(pn + 1).
    const S ex = x(pn) - kGoalX, ey = x(pn + 1) - kGoalY;
    S j = kW * (ex * ex + ey * ey);
    for (int i = 0; i < 2 * kMasses; ++i) {
      j += kWv * x(kV + i) * x(kV + i);
    }
    return j;
  }

 private:
  static constexpr int kV = 2 + 2 * kMasses;  // First velocity entry.

  // The force on b of the spring from a to b, y = (p_a, p_b, v_a, v_b):
  // F_b = -(k (L - l0) + c (v_b - v_a) . e) e, d = p_b - p_a, L = |d|,
  // e = d / L.
  template <class V>
  auto SpringForce(const V& y) const {
    using S = typename V::Scalar;
    using std::sqrt;
    const S dx = y(2) - y(0), dy = y(3) - y(1);
    const S len = sqrt(dx * dx + dy * dy);
    const S ex = dx / len, ey = dy / len;
    const S rate = (y(6) - y(4)) * ex + (y(7) - y(5)) * ey;
    const S tension = k_ * (len - kRest) + c_ * rate;
    return Vec<S, 2>(-tension * ex, -tension * ey);
  }

  static constexpr double kMass = 0.05, kRest = 0.1, kGravity = 9.81;
  static constexpr double kMaxSpeed = 2.0;
  static constexpr double kGoalX = 0.4, kGoalY = -1.0;
  static constexpr double kW = 1e3, kWv = 10;
  static constexpr double kReference = 0.0292283917;
  static constexpr const char* kSource =
      "computed: Hermite-Simpson + Ipopt (tol 1e-10), N = 50 uniform, "
      "straight-line guess; a value of that grid (N = 100: 0.0289943)";
  static constexpr double kTolerance = 1e-6;

  double k_, c_, T_;
};

}  // namespace trajbench::problems

#endif  // TRAJBENCH_PROBLEMS_MARIONETTE_H_
