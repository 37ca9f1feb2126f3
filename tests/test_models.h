// Problems that exercise every feature of the problem interface at once,
// for the transcription conformance tests: free final time, time-dependent
// dynamics, path constraints, nonlinear running and terminal costs.
#ifndef TRAJBENCH_TESTS_TEST_MODELS_H_
#define TRAJBENCH_TESTS_TEST_MODELS_H_

#include <cmath>

#include "trajbench/problem_model.h"

namespace trajbench::testing {

// x' = (x_2, u - 0.3 sin(x_1) + 0.1 t x_2), L = (u^2 + x_1^2 x_2^2) exp(-t/5),
// Phi = t_f + (x_1(t_f) - 1)^2 t_f, c = x_2^2 + u^2 - 25 <= 0; free or
// fixed t_f.
template <bool kFree>
struct KitchenSink {
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;
  static constexpr int kPath = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = kFree ? "test-kitchen-sink-free" : "test-kitchen-sink-fixed";
    m.description = "test model: every feature of the problem interface";
    return m;
  }
  explicit KitchenSink(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"x1", "x2"};
    i.control_names = {"u"};
    i.num_path = 1;
    i.free_final_time = kFree;
    i.final_time = 2.0;
    i.final_time_min = 0.5;
    i.final_time_max = 5.0;
    i.x_lower = {-10, -10};
    i.x_upper = {10, 10};
    i.u_lower = {-4};
    i.u_upper = {4};
    i.x0_lower = i.x0_upper = {0, 0};
    i.xf_lower = {1, 0};
    i.xf_upper = {1, 0};
    return i;
  }
  template <class S>
  Vec<S, 2> Dynamics(const S& t, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::sin;
    return Vec<S, 2>(x(1), u(0) - 0.3 * sin(x(0)) + 0.1 * t * x(1));
  }
  template <class S>
  S RunningCost(const S& t, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::exp;
    return (u(0) * u(0) + x(0) * x(0) * x(1) * x(1)) * exp(-t / 5.0);
  }
  template <class S>
  S TerminalCost(const S& tf, const Vec<S, 2>& x) const {
    return tf + (x(0) - 1.0) * (x(0) - 1.0) * tf;
  }
  template <class S>
  Vec<S, 1> PathConstraints(const S&, const Vec<S, 2>& x,
                            const Vec<S, 1>& u) const {
    return Vec<S, 1>(x(1) * x(1) + u(0) * u(0) - 25.0);
  }
};

// Minimum time, rest to rest over distance 1 with |u| <= 1: t_f* = 2
// (problems.md section 2), bang-bang with the switch at t_f / 2.
struct MinTimeDoubleIntegrator {
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-min-time-double-integrator";
    return m;
  }
  explicit MinTimeDoubleIntegrator(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"x", "v"};
    i.control_names = {"u"};
    i.free_final_time = true;
    i.final_time = 1.0;
    i.final_time_min = 0.05;
    i.final_time_max = 10.0;
    i.x_lower = {-kInfinity, -kInfinity};
    i.x_upper = {kInfinity, kInfinity};
    i.u_lower = {-1};
    i.u_upper = {1};
    i.x0_lower = i.x0_upper = {0, 0};
    i.xf_lower = i.xf_upper = {1, 0};
    i.has_reference = true;
    i.reference.objective = 2.0;
    i.reference.kind = ReferenceKind::kAnalytic;
    return i;
  }
  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    return Vec<S, 2>(x(1), u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  template <class S>
  S TerminalCost(const S& tf, const Vec<S, 2>&) const {
    return tf;
  }
};

}  // namespace trajbench::testing

#endif  // TRAJBENCH_TESTS_TEST_MODELS_H_

namespace trajbench::testing {

// Brachistochrone, PSOPT's version (problems.md section 4): x' = v sin th,
// y' = v cos th, v' = g cos th, from rest at the origin to (2, 2), minimum
// t_f. Analytic: the cycloid, t_f* = 0.824759143157.
struct Brachistochrone {
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-brachistochrone";
    return m;
  }
  explicit Brachistochrone(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"x", "y", "v"};
    i.control_names = {"theta"};
    i.free_final_time = true;
    i.final_time = 2.0;
    i.final_time_min = 0.0 + 1e-3;
    i.final_time_max = 10.0;
    i.x_lower = {0, 0, 0};
    i.x_upper = {20, 20, 20};
    i.u_lower = {0};
    i.u_upper = {2 * M_PI};
    i.x0_lower = i.x0_upper = {0, 0, 0};
    i.xf_lower = {2, 2, 0};
    i.xf_upper = {2, 2, 20};
    i.guess_times = {0, 1};
    i.guess_states = {0, 0, 0, 1, 1, 1};  // PSOPT: x, y, v linear 0 -> 1.
    i.guess_controls = {1, 1};
    i.has_reference = true;
    i.reference.objective = 0.824759143157;
    i.reference.kind = ReferenceKind::kAnalytic;
    return i;
  }
  template <class S>
  Vec<S, 3> Dynamics(const S&, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    using std::cos;
    using std::sin;
    return Vec<S, 3>(x(2) * sin(u(0)), x(2) * cos(u(0)), 9.8 * cos(u(0)));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  template <class S>
  S TerminalCost(const S& tf, const Vec<S, 3>&) const {
    return tf;
  }
};

}  // namespace trajbench::testing

namespace trajbench::testing {

// Scalar LQR (problems.md C1): x' = u, x(0) = 1, T = 1, x(T) free,
// J = 1/2 int (x^2 + u^2); x* = cosh(T - t)/cosh(T),
// u* = -sinh(T - t)/cosh(T), J* = tanh(T)/2.
struct LqrScalar {
  static constexpr int kStates = 1;
  static constexpr int kControls = 1;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-lqr-scalar";
    return m;
  }
  explicit LqrScalar(const Options&) {}
  ProblemInfo Info() const {
    ProblemInfo i;
    i.state_names = {"x"};
    i.control_names = {"u"};
    i.final_time = 1.0;
    i.x_lower = i.u_lower = i.xf_lower = {-kInfinity};
    i.x_upper = i.u_upper = i.xf_upper = {kInfinity};
    i.x0_lower = i.x0_upper = {1.0};
    i.has_reference = true;
    i.reference.objective = 0.5 * std::tanh(1.0);
    i.reference.kind = ReferenceKind::kAnalytic;
    return i;
  }
  template <class S>
  Vec<S, 1> Dynamics(const S&, const Vec<S, 1>&, const Vec<S, 1>& u) const {
    return Vec<S, 1>(u(0));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 1>& x, const Vec<S, 1>& u) const {
    return 0.5 * (x(0) * x(0) + u(0) * u(0));
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 1>&) const {
    return S(0.0);
  }
  bool AnalyticSolution(double t, double* x, double* u) const {
    x[0] = std::cosh(1.0 - t) / std::cosh(1.0);
    u[0] = -std::sinh(1.0 - t) / std::cosh(1.0);
    return true;
  }
};

}  // namespace trajbench::testing
