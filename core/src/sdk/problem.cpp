#include "trajbench/problem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>

#include "trajbench/numbers.h"
#include "trajbench/problem_model.h"
#include "trajbench/transcription.h"

namespace trajbench {

namespace internal {
std::string& ThreadProblemError() {
  thread_local std::string error;
  return error;
}
}  // namespace internal

std::string_view ReferenceKindName(ReferenceKind kind) {
  switch (kind) {
    case ReferenceKind::kAnalytic:
      return "analytic";
    case ReferenceKind::kVerifiedSource:
      return "verified_source";
    case ReferenceKind::kComputed:
      return "computed";
    case ReferenceKind::kUnverified:
      return "unverified";
  }
  return "unknown";
}

namespace {
std::string ValidatePlanning(const PlanningView& v, const ProblemInfo& info) {
  const int n = info.nx();
  auto index_ok = [](int i, int size) { return i >= 0 && i < size; };
  if (v.config_rate.size() != v.config.size())
    return "planning.config_rate must have one entry per config component";
  for (size_t k = 0; k < v.config.size(); ++k) {
    if (!index_ok(v.config[k], n)) return "planning.config index out of range";
    if (v.config_rate[k] != -1 && !index_ok(v.config_rate[k], n))
      return "planning.config_rate index out of range";
  }
  if (static_cast<int>(v.state_lower.size()) != n ||
      static_cast<int>(v.state_upper.size()) != n)
    return "planning.state_lower/state_upper need nx entries";
  for (int i = 0; i < n; ++i) {
    if (!(std::isfinite(v.state_lower[i]) && std::isfinite(v.state_upper[i]) &&
          v.state_lower[i] < v.state_upper[i]))
      return "planning bounds of " + info.state_names[i] +
             " must be finite with lower < upper";
  }
  if (static_cast<int>(v.control_lower.size()) != info.nu() ||
      static_cast<int>(v.control_upper.size()) != info.nu())
    return "planning.control_lower/control_upper need nu entries";
  for (int j = 0; j < info.nu(); ++j) {
    if (!(std::isfinite(v.control_lower[j]) &&
          std::isfinite(v.control_upper[j]) &&
          v.control_lower[j] <= v.control_upper[j]))
      return "planning bounds of " + info.control_names[j] +
             " must be finite with lower <= upper";
  }
  if (v.heading != -1 && (!index_ok(v.heading, n) || v.config.size() < 2))
    return "planning.heading needs a state index and two config components";
  for (int j : v.obstacles) {
    if (!index_ok(j, info.num_path))
      return "planning.obstacles index out of range of the path constraints";
  }
  if (v.goal_index.empty() || v.goal.size() != v.goal_index.size())
    return "planning.goal needs one value per goal_index entry";
  for (int i : v.goal_index) {
    if (!index_ok(i, n)) return "planning.goal_index out of range";
  }
  if (!(v.goal_tolerance > 0)) return "planning.goal_tolerance must be > 0";
  if (!(v.margin >= 0)) return "planning.margin must be >= 0";
  return "";
}

}  // namespace

std::string ProblemInfo::Validate() const {
  const size_t n = state_names.size(), m = control_names.size();
  if (n == 0) return "no states";
  auto check = [](const std::vector<double>& v, size_t size,
                  const char* what) -> std::string {
    if (v.size() != size) {
      return std::string(what) + " has " + std::to_string(v.size()) +
             " entries, expected " + std::to_string(size);
    }
    return "";
  };
  for (auto [v, size, what] : {std::tuple{&x_lower, n, "x_lower"},
                               {&x_upper, n, "x_upper"},
                               {&u_lower, m, "u_lower"},
                               {&u_upper, m, "u_upper"},
                               {&x0_lower, n, "x0_lower"},
                               {&x0_upper, n, "x0_upper"},
                               {&xf_lower, n, "xf_lower"},
                               {&xf_upper, n, "xf_upper"}}) {
    std::string e = check(*v, size, what);
    if (!e.empty()) return e;
  }
  // Every bound pair, by name: a lower bound above its upper one (or a NaN)
  // makes the NLP infeasible before any solver runs, and a message that
  // names the component saves the author a search.
  auto pair = [](const std::vector<double>& lo, const std::vector<double>& hi,
                 size_t i, const char* lo_name, const char* hi_name,
                 const std::string& what) -> std::string {
    if (std::isnan(lo[i]) || std::isnan(hi[i])) {
      return std::string(lo_name) + "[" + std::to_string(i) + "] or " +
             hi_name + "[" + std::to_string(i) + "] (" + what + ") is NaN";
    }
    if (lo[i] > hi[i]) {
      return std::string(lo_name) + "[" + std::to_string(i) +
             "] = " + FormatNumber(lo[i]) + " exceeds " + hi_name + "[" +
             std::to_string(i) + "] = " + FormatNumber(hi[i]) + " (" + what +
             ")";
    }
    return "";
  };
  for (size_t i = 0; i < n; ++i) {
    const std::string what = "state '" + state_names[i] + "'";
    for (auto [lo, hi, lo_name, hi_name] :
         {std::tuple{&x_lower, &x_upper, "x_lower", "x_upper"},
          {&x0_lower, &x0_upper, "x0_lower", "x0_upper"},
          {&xf_lower, &xf_upper, "xf_lower", "xf_upper"}}) {
      std::string e = pair(*lo, *hi, i, lo_name, hi_name, what);
      if (!e.empty()) return e;
    }
    // The boundary conditions must meet the path bounds at the end points.
    for (auto [lo, hi, end] : {std::tuple{&x0_lower, &x0_upper, "initial"},
                               {&xf_lower, &xf_upper, "final"}}) {
      if ((*lo)[i] > x_upper[i] || (*hi)[i] < x_lower[i]) {
        return std::string("the ") + end + " bounds [" +
               FormatNumber((*lo)[i]) + ", " + FormatNumber((*hi)[i]) +
               "] of " + what + " lie outside its bounds [" +
               FormatNumber(x_lower[i]) + ", " + FormatNumber(x_upper[i]) + "]";
      }
    }
  }
  for (size_t i = 0; i < m; ++i) {
    std::string e = pair(u_lower, u_upper, i, "u_lower", "u_upper",
                         "control '" + control_names[i] + "'");
    if (!e.empty()) return e;
  }
  if (!state_units.empty() && state_units.size() != n)
    return "state_units size";
  if (!control_units.empty() && control_units.size() != m)
    return "control_units size";
  if (free_final_time && !(final_time_min < final_time_max)) {
    return "free final time needs final_time_min < final_time_max";
  }
  if (free_final_time &&
      !(final_time >= final_time_min && final_time <= final_time_max)) {
    return "the final-time guess " + FormatNumber(final_time) +
           " lies outside [final_time_min, final_time_max] = [" +
           FormatNumber(final_time_min) + ", " + FormatNumber(final_time_max) +
           "]";
  }
  if (!(final_time > initial_time))
    return "final_time must exceed initial_time";
  if (!guess_times.empty()) {
    const size_t k = guess_times.size();
    if (k < 2 || guess_times.front() != 0.0 || guess_times.back() != 1.0) {
      return "guess_times must run from 0 to 1";
    }
    if (guess_states.size() != k * n || guess_controls.size() != k * m) {
      return "guess key frames have the wrong size";
    }
  }
  if (!xf_guess.empty()) {
    if (xf_guess.size() != n) {
      return "xf_guess has " + std::to_string(xf_guess.size()) +
             " entries, expected " + std::to_string(n);
    }
    for (size_t i = 0; i < n; ++i) {
      const double lo = std::max(x_lower[i], xf_lower[i]);
      const double hi = std::min(x_upper[i], xf_upper[i]);
      if (!(xf_guess[i] >= lo && xf_guess[i] <= hi)) {
        return "xf_guess[" + std::to_string(i) +
               "] = " + FormatNumber(xf_guess[i]) + " (state '" +
               state_names[i] + "') lies outside its final " + "bounds [" +
               FormatNumber(lo) + ", " + FormatNumber(hi) + "]";
      }
    }
  }
  if (default_intervals < 1) return "default_intervals must be positive";
  return planning.empty() ? "" : ValidatePlanning(planning, *this);
}

void PointStateBounds(const ProblemInfo& info, int i, bool first, bool last,
                      double* lower, double* upper) {
  double lo = info.x_lower[i], hi = info.x_upper[i];
  if (first) {
    lo = std::max(lo, info.x0_lower[i]);
    hi = std::min(hi, info.x0_upper[i]);
  }
  if (last) {
    lo = std::max(lo, info.xf_lower[i]);
    hi = std::min(hi, info.xf_upper[i]);
  }
  *lower = lo;
  *upper = hi;
}

void BoundaryGuess(const ProblemInfo& info, std::vector<double>* x0,
                   std::vector<double>* xf) {
  const int n = info.nx();
  auto pick = [](double lo, double hi, bool* known) {
    *known = true;
    if (std::isfinite(lo) && std::isfinite(hi)) return 0.5 * (lo + hi);
    if (std::isfinite(lo)) return lo;
    if (std::isfinite(hi)) return hi;
    *known = false;
    return 0.0;
  };
  x0->assign(n, 0.0);
  xf->assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    bool k0, kf;
    double a = pick(info.x0_lower[i], info.x0_upper[i], &k0);
    double b = pick(info.xf_lower[i], info.xf_upper[i], &kf);
    if (!info.xf_guess.empty()) {
      b = info.xf_guess[i];
      kf = true;
    }
    if (!k0 && kf) a = b;
    if (!kf && k0) b = a;
    auto clamp = [&](double v) {
      return std::clamp(v, info.x_lower[i], info.x_upper[i]);
    };
    (*x0)[i] = clamp(a);
    (*xf)[i] = clamp(b);
  }
}

Trajectory DefaultGuess(const ProblemInfo& info, const std::vector<double>& t) {
  const int n = info.nx(), m = info.nu();
  Trajectory g;
  g.nx = n;
  g.nu = m;
  g.t = t;
  g.state_interpolation = StateInterpolation::kLinear;
  g.control_interpolation = ControlInterpolation::kLinear;
  const double t0 = t.front(), span = t.back() - t.front();
  std::vector<double> frames_t = info.guess_times, frames_x = info.guess_states,
                      frames_u = info.guess_controls;
  if (frames_t.empty()) {
    std::vector<double> x0, xf;
    BoundaryGuess(info, &x0, &xf);
    frames_t = {0.0, 1.0};
    frames_x = x0;
    frames_x.insert(frames_x.end(), xf.begin(), xf.end());
    frames_u.assign(2 * m, 0.0);
  }
  Trajectory frames;
  frames.nx = n;
  frames.nu = m;
  frames.t = frames_t;
  frames.x = frames_x;
  frames.u = frames_u;
  g.x.resize(t.size() * n);
  g.u.resize(t.size() * m);
  for (size_t k = 0; k < t.size(); ++k) {
    double tau = (t[k] - t0) / span;
    frames.State(tau, &g.x[k * n]);
    frames.Control(tau, &g.u[k * m]);
  }
  return g;
}

Grid Grid::Uniform(int intervals) {
  Grid g;
  g.tau.resize(intervals + 1);
  for (int k = 0; k <= intervals; ++k) {
    g.tau[k] = static_cast<double>(k) / intervals;
  }
  g.tau.back() = 1.0;
  return g;
}

std::string Grid::Validate() const {
  if (tau.size() < 2) return "a grid needs at least one interval";
  if (tau.front() != 0.0 || tau.back() != 1.0) {
    return "normalized knot times must run from 0 to 1";
  }
  for (size_t k = 0; k + 1 < tau.size(); ++k) {
    if (!(tau[k + 1] > tau[k])) {
      return "knot times must be strictly increasing (at knot " +
             std::to_string(k + 1) + ")";
    }
  }
  return "";
}

std::vector<double> Grid::Times(double t0, double tf) const {
  std::vector<double> t(tau.size());
  for (size_t k = 0; k < tau.size(); ++k) t[k] = t0 + tau[k] * (tf - t0);
  return t;
}

}  // namespace trajbench
