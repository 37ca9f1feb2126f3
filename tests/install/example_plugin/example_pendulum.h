// A pendulum swing-up in fixed time, the model of the out-of-tree problem
// plugin (example_pendulum.cpp): written once, templated on the scalar, as
// the built-in problems are (../../../problems/).
//
//   q'' = -sin q - 0.1 q' + u,  |u| <= 5,  (q, q')(0) = 0,
//   (q, q')(2) = (pi, 0),  J = int_0^2 u^2 dt.
#ifndef TRAJBENCH_TESTS_INSTALL_EXAMPLE_PENDULUM_H_
#define TRAJBENCH_TESTS_INSTALL_EXAMPLE_PENDULUM_H_

#include <trajbench/problem_model.h>

#include <cmath>

namespace example {

class Pendulum {
 public:
  static constexpr int kStates = 2;
  static constexpr int kControls = 1;

  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "example-pendulum";
    m.version = "0.1";
    m.description = "pendulum swing-up in 2 s, min int u^2 (out of tree)";
    m.options = {
        {"damping",
         trajbench::OptionType::kDouble,
         "0.1",
         "q' coefficient",
         {}},
    };
    return m;
  }
  explicit Pendulum(const trajbench::Options& p)
      : damping_(p.GetDouble("damping")) {}

  trajbench::ProblemInfo Info() const {
    trajbench::ProblemInfo info;
    info.description = Meta().description;
    info.state_names = {"q", "dq"};
    info.state_units = {"rad", "rad/s"};
    info.control_names = {"u"};
    info.control_units = {"1/s^2"};
    info.final_time = 2.0;
    info.x_lower = {-2 * M_PI, -trajbench::kInfinity};
    info.x_upper = {2 * M_PI, trajbench::kInfinity};
    info.u_lower = {-5.0};
    info.u_upper = {5.0};
    info.x0_lower = info.x0_upper = {0.0, 0.0};
    info.xf_lower = info.xf_upper = {M_PI, 0.0};
    info.default_intervals = 40;
    return info;
  }

  template <class T>
  trajbench::Vec<T, 2> Dynamics(const T&, const trajbench::Vec<T, 2>& x,
                                const trajbench::Vec<T, 1>& u) const {
    using std::sin;
    return trajbench::Vec<T, 2>(x(1), -sin(x(0)) - damping_ * x(1) + u(0));
  }
  template <class T>
  T RunningCost(const T&, const trajbench::Vec<T, 2>&,
                const trajbench::Vec<T, 1>& u) const {
    return u(0) * u(0);
  }
  template <class T>
  T TerminalCost(const T&, const trajbench::Vec<T, 2>&) const {
    return T(0.0);
  }

 private:
  double damping_;
};

}  // namespace example

#endif  // TRAJBENCH_TESTS_INSTALL_EXAMPLE_PENDULUM_H_
