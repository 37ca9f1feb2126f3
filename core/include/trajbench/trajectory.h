// A continuous trajectory: knots plus the interpolant that the method's
// discretization implies, so that x(t), u(t) and x'(t) can be evaluated
// anywhere on [t_0, t_f] and mean the same thing for every method.
//
// Plain data: a Trajectory is built by transcriptions and initializers and
// read by the host; it may cross the plugin boundary by const reference or by
// value (its members are standard containers, guarded by the build tag).
// Evaluation is const and thread-safe.
#ifndef TRAJBENCH_TRAJECTORY_H_
#define TRAJBENCH_TRAJECTORY_H_

#include <string>
#include <string_view>
#include <vector>

namespace trajbench {

// How the state is interpolated between knots t_k and t_{k+1}, h = t_{k+1}-t_k.
enum class StateInterpolation {
  // Linear between x_k and x_{k+1}; x' is the constant slope.
  kLinear,
  // Cubic Hermite through (x_k, x'_k) and (x_{k+1}, x'_{k+1}) (the state
  // polynomial of Hargraves and Paris 1987; Hermite-Simpson's interpolant).
  // Needs `xdot`.
  kCubicHermite,
  // The quadratic through x_k and x_{k+1} with slope x'_k at t_k:
  // x = x_k + h x'_k p + (x_{k+1} - x_k - h x'_k) p^2, p = (t - t_k) / h.
  // Continuous; where the trapezoidal defect vanishes it equals Kelly 2017
  // eq. (4.10), the trapezoidal rule's interpolant. Needs `xdot`.
  kQuadratic,
  // Piecewise Lagrange: on each segment (segment_start), the polynomial
  // through the states at all of the segment's knots (orthogonal
  // collocation's state polynomial, of degree knots - 1); x' is its
  // derivative.
  kLagrange,
};

enum class ControlInterpolation {
  kZeroOrderHold,  // u = u_k on [t_k, t_{k+1}).
  kLinear,         // Linear between u_k and u_{k+1}.
  // Quadratic through u_k, u_mid_k (at t_k + h/2) and u_{k+1}, as in
  // Hermite-Simpson (Kelly 2017 eq. 4.16). Needs `u_mid`.
  kQuadraticMidpoint,
  // Piecewise Lagrange over the segments (segment_start): on each, the
  // polynomial through the controls at the segment's knots, its first knot
  // only if lagrange_control_first, its last only if lagrange_control_last
  // (a scheme's points without a control, such as Radau's end); at the
  // others the control is the polynomial's value.
  kLagrange,
};

std::string_view StateInterpolationName(StateInterpolation s);
std::string_view ControlInterpolationName(ControlInterpolation c);

// A solution's NLP multipliers as functions of time, in the form a
// transcription's NLP on another grid can start from (a refinement's warm
// start; TranscribedNlp::ToDuals, Nlp::InitialMultipliers). Each series
// holds `width` values per time, times in seconds and nondecreasing; it is
// linear between its times and constant beyond them. A transcription maps
// only its own Duals: their meaning follows its discretization.
struct DualSeries {
  int width = 0;
  std::vector<double> t;
  std::vector<double> values;  // values[i * width + j], t.size() * width.
  bool empty() const { return t.empty(); }
  // The series at `time` into out[0 .. width). Precondition: !empty().
  void At(double time, double* out) const;
};

struct Duals {
  // The costate estimate p(t), nx wide.
  DualSeries costate;
  // The path constraints' multipliers per second, num_path wide.
  DualSeries path;
  // Per second, the bound multipliers z_upper - z_lower of the states and
  // controls at the points inside the horizon, nx + nu wide.
  DualSeries bounds;
  // z_upper - z_lower of the first and the last point's states and
  // controls (nx + nu each: the boundary conditions' multipliers, point
  // masses rather than densities) and of a free final time (1 entry, or
  // none).
  std::vector<double> first, last, final_time;
  bool empty() const { return costate.empty(); }
};

struct Trajectory {
  int nx = 0;  // State dimension.
  int nu = 0;  // Control dimension.
  // Knot times in seconds, strictly increasing, size K >= 2.
  std::vector<double> t;
  // States at the knots, row-major by knot: x[k * nx + i], size K * nx.
  std::vector<double> x;
  // Controls at the knots: u[k * nu + j], size K * nu.
  std::vector<double> u;
  // State derivatives x'_k at the knots, as the method defines them (for
  // collocation, f(t_k, x_k, u_k)); size K * nx when the interpolant needs
  // them, else empty.
  std::vector<double> xdot;
  // Controls at interval midpoints: u_mid[k * nu + j], size (K - 1) * nu for
  // kQuadraticMidpoint, else empty.
  std::vector<double> u_mid;
  // Times (seconds) at which the method imposes the dynamics: its defect
  // constraint points. The harness measures defect_max there. May be empty
  // (an initial guess imposes nothing).
  std::vector<double> constraint_times;
  StateInterpolation state_interpolation = StateInterpolation::kLinear;
  ControlInterpolation control_interpolation = ControlInterpolation::kLinear;
  // Which interval a knot belongs to. By default t_k starts interval k
  // ([t_k, t_{k+1})); with left_limits the knot ends interval k - 1
  // ((t_{k-1}, t_k]), so x'(t_k) and a held control are the left limits.
  // Methods that impose the dynamics at the right end of an interval
  // (backward Euler, trapezoid) set it.
  bool left_limits = false;
  // kLagrange (state or control): the knot at which each segment starts,
  // increasing from 0; segment i has the knots segment_start[i] ..
  // segment_start[i + 1] (the last segment, .. K - 1), so neighbours share
  // their boundary knot, and at least 2 and at most kMaxSegmentKnots knots.
  // A time belongs to the last segment that starts at or before it.
  std::vector<int> segment_start;
  bool lagrange_control_first = true;
  bool lagrange_control_last = true;
  static constexpr int kMaxSegmentKnots = 64;
  // The multipliers of the solution this trajectory came from, where the
  // host asked its transcription for them (a refinement); else empty.
  Duals duals;

  int num_knots() const { return static_cast<int>(t.size()); }
  double initial_time() const { return t.front(); }
  double final_time() const { return t.back(); }

  // Empty if the sizes and times are consistent, else what is wrong.
  std::string Validate() const;

  // The interval k with t_k <= time < t_{k+1} (t_k < time <= t_{k+1} with
  // left_limits); times outside [t_0, t_f] map to the first or last
  // interval (the interpolant is extrapolated).
  int Interval(double time) const;
  // The segment of `time` (kLagrange), with the same extrapolation, and
  // the last knot of a segment.
  int Segment(double time) const;
  int SegmentEnd(int segment) const;

  // Evaluate the interpolant at `time`. Outputs have nx (state, rate) and nu
  // (control) entries. Precondition: Validate() is empty.
  void State(double time, double* x_out) const;
  void StateRate(double time, double* xdot_out) const;
  void Control(double time, double* u_out) const;
};

}  // namespace trajbench

#endif  // TRAJBENCH_TRAJECTORY_H_
