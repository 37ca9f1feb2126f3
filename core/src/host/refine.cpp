// Mesh refinement's settings and strategies. The h strategy follows the
// refinement in Betts, "Practical Methods for Optimal Control and
// Estimation Using Nonlinear Programming", 2nd ed. (SIAM 2010), sec. 4.7:
// every interval whose relative local error exceeds the tolerance is
// divided, into as many pieces as its order, observed between passes,
// predicts the tolerance needs (two where it is not yet known), and each
// pass starts from the previous solution. The ph strategy
// is the p-then-h rule of Patterson, Hager and Rao, "A ph mesh refinement
// method for optimal control", Optim. Control Appl. Meth. 36(4), 2015: an
// interval's degree n is raised by the number of degrees that an error
// falling by a factor n per degree needs, and an interval that would need
// more than the largest degree is split into intervals of the smallest.
#include "host/refine.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <sstream>

#include "host/loader.h"
#include "trajbench/numbers.h"

namespace trajbench::host {
namespace {

// Through the one number parser (trajbench/numbers.h).
double PositiveReal(const std::string& value) {
  const std::optional<double> v = ParseReal(value);
  if (!v || !std::isfinite(*v) || !(*v > 0)) {
    throw UsageError(
        fmt::format("'{}' is not a positive finite number", value));
  }
  return *v;
}

int IntAtLeast(const std::string& value, int min) {
  const std::optional<int> v = ParseInt(value);
  if (!v || *v < min || *v > 1'000'000) {
    throw UsageError(
        fmt::format("'{}' is not an integer from {} to 1000000", value, min));
  }
  return *v;
}

}  // namespace

std::string RefineSettings::Check() const {
  if (min_degree > max_degree) {
    return fmt::format("min_degree {} is above max_degree {}", min_degree,
                       max_degree);
  }
  return "";
}

nlohmann::json RefineSettings::ToJson() const {
  nlohmann::json j = {{"strategy", strategy},
                      {"tolerance", tolerance},
                      {"max_passes", max_passes},
                      {"max_intervals", max_intervals}};
  if (strategy == "ph") {
    j["min_degree"] = min_degree;
    j["max_degree"] = max_degree;
  }
  return j;
}

RefineSettings RefineSettings::FromJson(const nlohmann::json& j) {
  RefineSettings s;
  s.strategy = j.at("strategy").get<std::string>();
  s.tolerance = j.at("tolerance").get<double>();
  s.max_passes = j.at("max_passes").get<int>();
  s.max_intervals = j.at("max_intervals").get<int>();
  if (s.strategy == "ph") {
    s.min_degree = j.at("min_degree").get<int>();
    s.max_degree = j.at("max_degree").get<int>();
  }
  return s;
}

void SetRefineKey(const std::string& key, const std::string& value,
                  RefineSettings* s) {
  if (key == "tolerance") {
    s->tolerance = PositiveReal(value);
  } else if (key == "max_passes") {
    s->max_passes = IntAtLeast(value, 1);
  } else if (key == "max_intervals") {
    s->max_intervals = IntAtLeast(value, 1);
  } else if (key == "strategy") {
    if (value != "h" && value != "ph") {
      throw UsageError(
          fmt::format("unknown strategy '{}' (known: h, ph)", value));
    }
    s->strategy = value;
  } else if (key == "min_degree") {
    s->min_degree = IntAtLeast(value, 1);
  } else if (key == "max_degree") {
    s->max_degree = IntAtLeast(value, 1);
  } else {
    throw UsageError(
        "unknown key (known: tolerance, max_passes, max_intervals, strategy, "
        "min_degree, max_degree)");
  }
}

RefineSettings ParseRefine(const std::string& text) {
  RefineSettings s;
  std::stringstream ss(text);
  std::string term;
  while (std::getline(ss, term, ',')) {
    if (term.empty()) continue;
    const auto eq = term.find('=');
    if (eq == std::string::npos || eq == 0) {
      throw UsageError("--refine: malformed term '" + term +
                       "': expected KEY=VALUE");
    }
    const std::string key = term.substr(0, eq);
    try {
      SetRefineKey(key, term.substr(eq + 1), &s);
    } catch (const UsageError& e) {
      throw UsageError(fmt::format("--refine: key '{}': {}", key, e.what()));
    }
  }
  if (std::string bad = s.Check(); !bad.empty()) {
    throw UsageError("--refine: " + bad);
  }
  return s;
}

namespace {

// Whether interval k is flagged in `violating` (empty: none is).
bool Violates(const std::vector<char>& violating, int k) {
  return k < static_cast<int>(violating.size()) && violating[k] != 0;
}

// The intervals to change, the largest errors first: an error that could
// not be measured (NaN) counts as too large; a violating interval is one
// whatever its error.
std::vector<int> Offenders(const std::vector<double>& errors,
                           const std::vector<char>& violating,
                           double tolerance) {
  auto error = [&](int k) {
    return std::isnan(errors[k]) ? INFINITY : errors[k];
  };
  std::vector<int> order;
  for (int k = 0; k < static_cast<int>(errors.size()); ++k) {
    if (error(k) > tolerance || Violates(violating, k)) order.push_back(k);
  }
  std::stable_sort(order.begin(), order.end(),
                   [&](int a, int b) { return error(a) > error(b); });
  return order;
}

// The mesh with interval k replaced by `pieces` equal intervals of degree
// `degree[k]` each (pieces[k] = 1: unchanged but for the degree).
Mesh Rebuild(const Mesh& mesh, const std::vector<int>& pieces,
             const std::vector<int>& degree) {
  Mesh out;
  for (int k = 0; k < mesh.intervals(); ++k) {
    for (int i = 0; i < pieces[k]; ++i) {
      out.tau.push_back(mesh.tau[k] +
                        (mesh.tau[k + 1] - mesh.tau[k]) * i / pieces[k]);
      if (!mesh.degrees.empty()) out.degrees.push_back(degree[k]);
    }
  }
  out.tau.push_back(mesh.tau.back());
  return out;
}

}  // namespace

Mesh HMesh(const Mesh& mesh, const std::vector<double>& errors,
           const std::vector<char>& violating, double tolerance,
           int max_intervals, Lineage* lineage) {
  const int n = mesh.intervals();
  const bool known = static_cast<int>(lineage->pieces.size()) == n &&
                     static_cast<int>(lineage->parent_error.size()) == n;
  std::vector<int> pieces(n, 1);
  int intervals = n;
  for (int k : Offenders(errors, violating, tolerance)) {
    if (intervals >= max_intervals) break;
    // Betts (2010, sec. 4.7.4) predicts an interval's error after its
    // division into m pieces as error / m^q, q = p - r + 1 the local order
    // of a method of order p reduced by r where the solution is not smooth
    // (a switch, a singular arc, an active state constraint), and takes r
    // from the errors of successive passes: here q from the interval's
    // parent. Pieces are capped at 5 per pass, for a prediction that is
    // only as good as the order it extrapolates.
    int m = 2;
    if (known && errors[k] > tolerance && lineage->pieces[k] >= 2 &&
        lineage->parent_error[k] > 0 && std::isfinite(errors[k]) &&
        std::isfinite(lineage->parent_error[k])) {
      const double q =
          std::clamp(std::log(lineage->parent_error[k] / errors[k]) /
                         std::log(lineage->pieces[k]),
                     1.0, 8.0);
      m = static_cast<int>(std::clamp(
          std::ceil(std::pow(errors[k] / tolerance, 1.0 / q)), 2.0, 5.0));
    }
    m = std::min(m, max_intervals - intervals + 1);
    pieces[k] = m;
    intervals += m - 1;
  }
  if (intervals == n) return mesh;
  Lineage next;
  for (int k = 0; k < n; ++k) {
    // A piece of an interval split for its violation alone has no order
    // to learn from: its parent's error was within the tolerance.
    const bool for_error = errors[k] > tolerance || std::isnan(errors[k]);
    for (int i = 0; i < pieces[k]; ++i) {
      next.parent_error.push_back(pieces[k] > 1 ? (for_error ? errors[k] : NAN)
                                  : known       ? lineage->parent_error[k]
                                                : NAN);
      next.pieces.push_back(pieces[k] > 1 ? pieces[k]
                            : known       ? lineage->pieces[k]
                                          : 1);
    }
  }
  *lineage = std::move(next);
  return Rebuild(mesh, pieces, mesh.degrees);
}

Mesh PhMesh(const Mesh& mesh, const std::vector<double>& errors,
            const std::vector<char>& violating, const RefineSettings& s) {
  std::vector<int> pieces(mesh.intervals(), 1);
  std::vector<int> degree = mesh.degrees;
  int intervals = mesh.intervals();
  bool changed = false;
  for (int k : Offenders(errors, violating, s.tolerance)) {
    const int n = mesh.degrees[k];
    if (Violates(violating, k)) {
      if (intervals + 1 > s.max_intervals) continue;
      pieces[k] = 2;
      intervals += 1;
      changed = true;
      continue;
    }
    // log_n of the error's ratio to the tolerance (a degree of 1, whose
    // log is 0, counts as 2); an unmeasured or huge error splits.
    double raise =
        std::ceil(std::log(errors[k] / s.tolerance) / std::log(std::max(n, 2)));
    if (!(raise < 1000)) raise = 1000;
    const long raised = n + std::max(1L, static_cast<long>(raise));
    if (raised <= s.max_degree) {
      degree[k] = static_cast<int>(raised);
      changed = true;
      continue;
    }
    const long split =
        std::max<long>(2, (raised + s.min_degree - 1) / s.min_degree);
    if (intervals + split - 1 > s.max_intervals) continue;
    pieces[k] = static_cast<int>(split);
    degree[k] = s.min_degree;
    intervals += static_cast<int>(split) - 1;
    changed = true;
  }
  if (!changed) return mesh;
  return Rebuild(mesh, pieces, degree);
}

}  // namespace trajbench::host
