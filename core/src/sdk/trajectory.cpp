#include "trajbench/trajectory.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "trajbench/lagrange.h"

namespace trajbench {

void DualSeries::At(double time, double* out) const {
  // The first time after `time`: the series is constant before t.front()
  // and from t.back() on, linear in between (equal times, a jump, take the
  // later value).
  const auto next = std::upper_bound(t.begin(), t.end(), time);
  const int j = static_cast<int>(next - t.begin());
  const int n = static_cast<int>(t.size());
  if (j == 0 || j == n) {
    const double* v = &values[(j == 0 ? 0 : n - 1) * width];
    std::copy(v, v + width, out);
    return;
  }
  const double a = (time - t[j - 1]) / (t[j] - t[j - 1]);
  for (int i = 0; i < width; ++i) {
    out[i] = (1 - a) * values[(j - 1) * width + i] + a * values[j * width + i];
  }
}

std::string_view StateInterpolationName(StateInterpolation s) {
  switch (s) {
    case StateInterpolation::kLinear:
      return "linear";
    case StateInterpolation::kCubicHermite:
      return "cubic_hermite";
    case StateInterpolation::kQuadratic:
      return "quadratic";
    case StateInterpolation::kLagrange:
      return "lagrange";
  }
  return "unknown";
}

std::string_view ControlInterpolationName(ControlInterpolation c) {
  switch (c) {
    case ControlInterpolation::kZeroOrderHold:
      return "zero_order_hold";
    case ControlInterpolation::kLinear:
      return "linear";
    case ControlInterpolation::kQuadraticMidpoint:
      return "quadratic_midpoint";
    case ControlInterpolation::kLagrange:
      return "lagrange";
  }
  return "unknown";
}

std::string Trajectory::Validate() const {
  const size_t k = t.size();
  if (nx <= 0 || nu < 0) return "trajectory has no state dimension";
  if (k < 2) return "trajectory has fewer than 2 knots";
  for (size_t i = 0; i + 1 < k; ++i) {
    if (!(t[i + 1] > t[i])) {
      return "knot times are not strictly increasing at knot " +
             std::to_string(i + 1);
    }
  }
  if (x.size() != k * nx)
    return "x has " + std::to_string(x.size()) + " entries, expected K*nx";
  if (u.size() != k * nu)
    return "u has " + std::to_string(u.size()) + " entries, expected K*nu";
  const bool needs_xdot = state_interpolation != StateInterpolation::kLinear &&
                          state_interpolation != StateInterpolation::kLagrange;
  if (needs_xdot && xdot.size() != k * nx) {
    return "the state interpolant needs xdot at every knot";
  }
  if (control_interpolation == ControlInterpolation::kQuadraticMidpoint &&
      u_mid.size() != (k - 1) * nu) {
    return "the control interpolant needs u_mid for every interval";
  }
  const bool lagrange_control =
      control_interpolation == ControlInterpolation::kLagrange;
  if (state_interpolation == StateInterpolation::kLagrange ||
      lagrange_control) {
    if (segment_start.empty() || segment_start.front() != 0) {
      return "the Lagrange interpolant needs segments starting at knot 0";
    }
    for (size_t i = 0; i < segment_start.size(); ++i) {
      const int first = segment_start[i];
      const int last = SegmentEnd(static_cast<int>(i));
      const int knots = last - first + 1;
      const int nodes = knots - (lagrange_control_first ? 0 : 1) -
                        (lagrange_control_last ? 0 : 1);
      if (knots < 2 || knots > kMaxSegmentKnots ||
          (lagrange_control && nu > 0 && nodes < 1)) {
        return "Lagrange segment " + std::to_string(i) + " (knots " +
               std::to_string(first) + " to " + std::to_string(last) +
               ") needs 2 to " + std::to_string(kMaxSegmentKnots) +
               " knots, with at least one control node";
      }
    }
  }
  return "";
}

int Trajectory::SegmentEnd(int segment) const {
  return segment + 1 < static_cast<int>(segment_start.size())
             ? segment_start[segment + 1]
             : num_knots() - 1;
}

int Trajectory::Segment(double time) const {
  // The last segment that starts at or before `time`.
  auto it = std::upper_bound(
      segment_start.begin() + 1, segment_start.end(), time,
      [this](double value, int knot) { return value < t[knot]; });
  return static_cast<int>(it - segment_start.begin()) - 1;
}

namespace {

// The Lagrange interpolant through values[k * dim ..] at the knots
// t[first..last] that `node` admits, at `time`, and its time derivative
// into `dout` if not null. The knots are mapped to [-1, 1] (lagrange.h).
template <class Node>
void SegmentLagrange(const std::vector<double>& t, int first, int last,
                     Node node, const std::vector<double>& values, int dim,
                     double time, double* out, double* dout) {
  constexpr int kMax = Trajectory::kMaxSegmentKnots;
  double xi[kMax], l[kMax], dl[kMax];
  int knot[kMax];
  int n = 0;
  const double a = t[first], b = t[last];
  const double scale = 2 / (b - a);
  for (int k = first; k <= last; ++k) {
    if (!node(k)) continue;
    xi[n] = -1 + (t[k] - a) * scale;
    knot[n++] = k;
  }
  // The weights of at most 64 nodes, on the stack: no allocation per
  // evaluation (the re-simulation calls this thousands of times).
  double w[kMax];
  BarycentricWeights(xi, n, w);
  LagrangeBasis(xi, w, n, -1 + (time - a) * scale, l,
                dout != nullptr ? dl : nullptr);
  for (int i = 0; i < dim; ++i) {
    double v = 0, d = 0;
    for (int j = 0; j < n; ++j) {
      const double y = values[knot[j] * dim + i];
      v += l[j] * y;
      d += dl[j] * y;
    }
    if (out != nullptr) out[i] = v;
    if (dout != nullptr) dout[i] = d * scale;
  }
}

}  // namespace

int Trajectory::Interval(double time) const {
  const int last = num_knots() - 2;
  if (time <= t.front()) return 0;
  if (time >= t.back()) return last;
  auto it = left_limits ? std::lower_bound(t.begin(), t.end(), time)
                        : std::upper_bound(t.begin(), t.end(), time);
  return std::min(last, static_cast<int>(it - t.begin()) - 1);
}

void Trajectory::State(double time, double* out) const {
  if (state_interpolation == StateInterpolation::kLagrange) {
    const int i = Segment(time);
    SegmentLagrange(
        t, segment_start[i], SegmentEnd(i), [](int) { return true; }, x, nx,
        time, out, nullptr);
    return;
  }
  const int k = Interval(time);
  const double h = t[k + 1] - t[k];
  const double s = time - t[k];
  const double p = s / h;
  const double* x0 = &x[k * nx];
  const double* x1 = &x[(k + 1) * nx];
  switch (state_interpolation) {
    case StateInterpolation::kLinear:
      for (int i = 0; i < nx; ++i) out[i] = x0[i] + p * (x1[i] - x0[i]);
      return;
    case StateInterpolation::kCubicHermite: {
      // The cubic Hermite polynomial through (x_k, x'_k) and
      // (x_{k+1}, x'_{k+1}) (Hargraves and Paris 1987).
      const double* f0 = &xdot[k * nx];
      const double* f1 = &xdot[(k + 1) * nx];
      const double p2 = p * p, p3 = p2 * p;
      const double a = 2 * p3 - 3 * p2 + 1, b = h * (p3 - 2 * p2 + p);
      const double c = -2 * p3 + 3 * p2, d = h * (p3 - p2);
      for (int i = 0; i < nx; ++i) {
        out[i] = a * x0[i] + b * f0[i] + c * x1[i] + d * f1[i];
      }
      return;
    }
    case StateInterpolation::kQuadratic: {
      const double* f0 = &xdot[k * nx];
      for (int i = 0; i < nx; ++i) {
        out[i] = x0[i] + f0[i] * s + (x1[i] - x0[i] - h * f0[i]) * p * p;
      }
      return;
    }
    case StateInterpolation::kLagrange:
      return;  // Above.
  }
}

void Trajectory::StateRate(double time, double* out) const {
  if (state_interpolation == StateInterpolation::kLagrange) {
    const int i = Segment(time);
    SegmentLagrange(
        t, segment_start[i], SegmentEnd(i), [](int) { return true; }, x, nx,
        time, nullptr, out);
    return;
  }
  const int k = Interval(time);
  const double h = t[k + 1] - t[k];
  const double s = time - t[k];
  const double p = s / h;
  const double* x0 = &x[k * nx];
  const double* x1 = &x[(k + 1) * nx];
  switch (state_interpolation) {
    case StateInterpolation::kLinear:
      for (int i = 0; i < nx; ++i) out[i] = (x1[i] - x0[i]) / h;
      return;
    case StateInterpolation::kCubicHermite: {
      const double* f0 = &xdot[k * nx];
      const double* f1 = &xdot[(k + 1) * nx];
      const double p2 = p * p;
      const double a = (6 * p2 - 6 * p) / h, b = 3 * p2 - 4 * p + 1;
      const double c = (-6 * p2 + 6 * p) / h, d = 3 * p2 - 2 * p;
      for (int i = 0; i < nx; ++i) {
        out[i] = a * x0[i] + b * f0[i] + c * x1[i] + d * f1[i];
      }
      return;
    }
    case StateInterpolation::kQuadratic: {
      const double* f0 = &xdot[k * nx];
      for (int i = 0; i < nx; ++i) {
        out[i] = f0[i] + 2 * p * (x1[i] - x0[i] - h * f0[i]) / h;
      }
      return;
    }
    case StateInterpolation::kLagrange:
      return;  // Above.
  }
}

void Trajectory::Control(double time, double* out) const {
  if (nu == 0) return;
  if (control_interpolation == ControlInterpolation::kLagrange) {
    const int i = Segment(time);
    const int first = segment_start[i], last = SegmentEnd(i);
    const bool with_first = lagrange_control_first;
    const bool with_last = lagrange_control_last;
    SegmentLagrange(
        t, first, last,
        [=](int k) {
          return (k != first || with_first) && (k != last || with_last);
        },
        u, nu, time, out, nullptr);
    return;
  }
  const int k = Interval(time);
  const double h = t[k + 1] - t[k];
  const double p = (time - t[k]) / h;
  const double* u0 = &u[k * nu];
  const double* u1 = &u[(k + 1) * nu];
  switch (control_interpolation) {
    case ControlInterpolation::kZeroOrderHold: {
      // The held value is the one at the knot that owns the interval.
      const bool right = left_limits ? time > t.front() : time >= t.back();
      const double* src = right ? u1 : u0;
      std::copy(src, src + nu, out);
      return;
    }
    case ControlInterpolation::kLinear:
      for (int j = 0; j < nu; ++j) out[j] = u0[j] + p * (u1[j] - u0[j]);
      return;
    case ControlInterpolation::kQuadraticMidpoint: {
      // Lagrange basis on the nodes p = 0, 1/2, 1 (Kelly 2017, eq. 4.16).
      const double* um = &u_mid[k * nu];
      const double l0 = 2 * (p - 0.5) * (p - 1);
      const double lm = -4 * p * (p - 1);
      const double l1 = 2 * p * (p - 0.5);
      for (int j = 0; j < nu; ++j)
        out[j] = l0 * u0[j] + lm * um[j] + l1 * u1[j];
      return;
    }
    case ControlInterpolation::kLagrange:
      return;  // Above.
  }
}

}  // namespace trajbench
