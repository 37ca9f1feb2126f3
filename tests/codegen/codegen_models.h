// Models for the tests of generated derivative code (codegen_test.cpp):
// every function the tracer knows, a structural parameter, branches, and a
// term whose derivatives are infinite where its weight is zero. Their code
// is generated at build time by generate_test_derivatives.cpp.
#ifndef TRAJBENCH_TESTS_CODEGEN_CODEGEN_MODELS_H_
#define TRAJBENCH_TESTS_CODEGEN_CODEGEN_MODELS_H_

#include <cmath>
#include <string>

#include "trajbench/problem_model.h"

namespace trajbench::testing {

inline ProblemInfo BoxInfo(int nx, int nu, int nc, double lo, double hi) {
  ProblemInfo i;
  for (int j = 0; j < nx; ++j) {
    i.state_names.push_back(std::string("x").append(std::to_string(j)));
    i.x_lower.push_back(lo);
    i.x_upper.push_back(hi);
    i.x0_lower.push_back(lo);
    i.x0_upper.push_back(hi);
    i.xf_lower.push_back(lo);
    i.xf_upper.push_back(hi);
  }
  for (int j = 0; j < nu; ++j) {
    i.control_names.push_back(std::string("u").append(std::to_string(j)));
    i.u_lower.push_back(lo);
    i.u_upper.push_back(hi);
  }
  i.num_path = nc;
  i.final_time = 1.0;
  return i;
}

// Every function and operator of trace.h (that Eigen's AutoDiffScalar,
// which OcpProblem's first derivatives use, also has), and a parameter `power`
// that changes the tape's structure when it is 1 (pow(a, 1) is a). Box [0.2,
// 0.6]: inside every function's domain.
struct EveryFunction {
  static constexpr int kStates = 3;
  static constexpr int kControls = 1;
  static constexpr int kPath = 2;
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-every-function";
    m.options = {{"power", OptionType::kDouble, "2.5", "exponent", {}},
                 {"scale", OptionType::kDouble, "1.5", "a factor", {}}};
    return m;
  }
  explicit EveryFunction(const Options& o)
      : p_(o.GetDouble("power")), k_(o.GetDouble("scale")) {}
  ProblemInfo Info() const { return BoxInfo(3, 1, 2, 0.2, 0.6); }
  template <class S>
  Vec<S, 3> Dynamics(const S& t, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    using std::acos, std::asin, std::atan2, std::cos, std::cosh, std::exp,
        std::log, std::pow, std::sin, std::sinh, std::sqrt, std::tan, std::tanh;
    const S a = sin(x(0)) * cos(x(1)) + tan(x(2)) / (1.0 + u(0));
    const S b = exp(x(0) * u(0)) - log(x(1)) * sqrt(x(2)) + t * x(0);
    const S c = -tanh(x(0) - x(1)) + sinh(u(0)) * cosh(x(2));
    const S d = S(x(0) * x(2));
    return Vec<S, 3>(k_ * a - asin(x(1)), b / c + acos(x(2) * u(0)),
                     atan2(x(0), x(1) + u(0)) * x(2) + pow(d, p_) - 2.0 / x(1));
  }
  template <class S>
  S RunningCost(const S&, const Vec<S, 3>& x, const Vec<S, 1>& u) const {
    return u(0) * u(0) * x(0) + x(1) * x(2) - 3.0;
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 3>& x) const {
    return x(0) * x(0);
  }
  template <class S>
  Vec<S, 2> PathConstraints(const S& t, const Vec<S, 3>& x,
                            const Vec<S, 1>& u) const {
    using std::exp;
    return Vec<S, 2>(x(0) * x(1) * u(0) - 1.0, exp(-t * x(2)) + 0.0 * u(0));
  }

 private:
  double p_, k_;
};

// Two states, one control, L = u^2, Phi = 0: the part of the models below
// that their tests do not look at.
struct TwoStatesOneControl {
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;
  template <class S>
  S RunningCost(const S&, const Vec<S, 2>&, const Vec<S, 1>& u) const {
    return u(0) * u(0);
  }
  template <class S>
  S TerminalCost(const S&, const Vec<S, 2>&) const {
    return S(0.0);
  }
};

// Branches on x_0 (traced at the box's midpoint 0.5: the first branch) and
// an abs of x_1 - 0.3 (traced positive).
struct Branchy : TwoStatesOneControl {
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-branchy";
    return m;
  }
  explicit Branchy(const Options&) {}
  ProblemInfo Info() const { return BoxInfo(2, 1, 0, -1.0, 2.0); }
  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::abs, std::sin;
    S f0;
    if (x(0) > 0.0) {
      f0 = x(0) * x(0) * x(1);
    } else {
      f0 = sin(x(1)) * x(0) * u(0);
    }
    return Vec<S, 2>(f0, abs(x(1) - 0.3) * x(1) * u(0));
  }
};

// f_1 = sqrt(x_0): its derivatives are infinite at x_0 = 0, where a point
// Hessian with mu_1 = 0 is still finite (the term has zero weight).
struct ZeroWeightSqrt : TwoStatesOneControl {
  static PluginMeta Meta() {
    PluginMeta m;
    m.name = "test-zero-weight-sqrt";
    return m;
  }
  explicit ZeroWeightSqrt(const Options&) {}
  ProblemInfo Info() const { return BoxInfo(2, 1, 0, 0.0, 1.0); }
  template <class S>
  Vec<S, 2> Dynamics(const S&, const Vec<S, 2>& x, const Vec<S, 1>& u) const {
    using std::sqrt;
    return Vec<S, 2>(x(0) * x(1) * u(0), sqrt(x(0)));
  }
};

}  // namespace trajbench::testing

#define TRAJBENCH_CODEGEN_TEST_MODELS(X) \
  X(EveryFunction), X(Branchy), X(ZeroWeightSqrt)

#endif  // TRAJBENCH_TESTS_CODEGEN_CODEGEN_MODELS_H_
