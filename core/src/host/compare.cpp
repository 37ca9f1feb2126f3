#include "host/compare.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <vector>

#include "host/loader.h"
#include "host/report.h"
#include "host/stats.h"
#include "host/store.h"

namespace trajbench::host {
namespace {

// One repetition of a cell, as either kind of side records it.
struct Rep {
  std::string status, verdict, parts, build;
  bool feasible = false;
  double objective = NAN, objective_tolerance = NAN;
  double solve_time = NAN, cpu_time = NAN;
  double iterations = NAN;
};

struct Cell {
  std::string method;
  std::vector<Rep> reps;
};

struct Side {
  std::string path;
  std::map<std::string, Cell> cells;  // By name.
};

Rep FromRecord(const RunRecord& r) {
  Rep rep;
  rep.status = r.Text(Field::status);
  rep.verdict = r.Text(Field::verdict);
  rep.parts = r.Text(Field::infeasible_parts);
  rep.build = r.Text(Field::build);
  rep.feasible = r.Flag(Field::feasible);
  rep.objective = r.Real(Field::objective);
  rep.objective_tolerance = r.Real(Field::objective_tolerance);
  rep.solve_time = r.Real(Field::solve_time);
  rep.cpu_time = r.Real(Field::solve_cpu_time);
  rep.iterations = r.Real(Field::iterations);
  return rep;
}

Side Read(const std::string& path) {
  Side side;
  side.path = path;
  if (path.size() > 5 && path.substr(path.size() - 5) == ".json") {
    std::ifstream in(path);
    if (!in) throw UsageError(fmt::format("no such baseline file '{}'", path));
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const std::exception& e) {
      throw UsageError(
          fmt::format("'{}' is not a baseline file: {}", path, e.what()));
    }
    if (!j.contains("cells") || !j["cells"].is_object()) {
      throw UsageError(fmt::format(
          "'{}' is not a baseline file (no \"cells\" object)", path));
    }
    // Baseline names end in " rep=K": repetitions of one cell.
    static const std::regex rep(" rep=[0-9]+$");
    static const std::regex method(" ([^ ]+) seed=[0-9-]+$");
    for (const auto& [name, cell] : j["cells"].items()) {
      const std::string base = std::regex_replace(name, rep, "");
      std::smatch m;
      Cell& c = side.cells[base];
      if (std::regex_search(base, m, method)) c.method = m[1];
      try {
        c.reps.push_back(FromRecord(RecordFromJson(cell)));
      } catch (const std::invalid_argument& e) {
        throw UsageError(
            fmt::format("'{}': cell '{}': {}", path, name, e.what()));
      }
    }
    return side;
  }
  Store store(path, StoreMode::kReadOnly);
  for (const RunRecord& r : ReadRuns(store)) {
    const std::string knots =
        r[Field::knots].is_null() ? "" : r[Field::knots].dump();
    const std::string name =
        fmt::format("{} N={}{} {} seed={}", r.Text(Field::problem_label),
                    r.Real(Field::intervals), knots.empty() ? "" : " " + knots,
                    r.Text(Field::method), r.Real(Field::seed));
    Cell& c = side.cells[name];
    c.method = r.Text(Field::method);
    c.reps.push_back(FromRecord(r));
  }
  return side;
}

// The most common value (the first seen among equals).
std::string Mode(const std::vector<Rep>& reps, std::string Rep::*field) {
  std::map<std::string, int> count;
  std::string best;
  int most = 0;
  for (const Rep& r : reps) {
    if (++count[r.*field] > most) {
      most = count[r.*field];
      best = r.*field;
    }
  }
  return best;
}

std::vector<double> Values(const std::vector<Rep>& reps, double Rep::*field) {
  std::vector<double> v;
  for (const Rep& r : reps) {
    if (std::isfinite(r.*field)) v.push_back(r.*field);
  }
  return v;
}

bool Ok(const std::string& status) {
  return status == "solved" || status == "acceptable";
}

struct Row {
  std::string name, method;
  std::string status_a, status_b, verdict_a, verdict_b;
  int n_a = 0, n_b = 0;
  double objective_a = NAN, objective_b = NAN;
  bool drift = false;
  Interval time_a, time_b;
  double median_a = NAN, median_b = NAN, cpu_a = NAN, cpu_b = NAN;
  Ratio ratio;
  double p = NAN;
  bool significant = false;
  std::vector<std::string> regressions, improvements, notes;
  // The plugins (and host) whose build differs: "name version#id -> ...".
  std::vector<std::string> rebuilt;
};

// The parts of Cell::build ("name@version#id;...;host#id") that differ.
std::vector<std::string> Rebuilt(const std::string& a, const std::string& b) {
  std::vector<std::string> out;
  if (a.empty() || b.empty() || a == b) return out;
  auto split = [](const std::string& s) {
    std::vector<std::string> parts;
    std::stringstream in(s);
    std::string p;
    while (std::getline(in, p, ';')) parts.push_back(p);
    return parts;
  };
  const auto pa = split(a), pb = split(b);
  for (size_t i = 0; i < std::max(pa.size(), pb.size()); ++i) {
    const std::string x = i < pa.size() ? pa[i] : "-";
    const std::string y = i < pb.size() ? pb[i] : "-";
    if (x == y) continue;
    const std::string name = x.substr(0, x.find_first_of("@#"));
    out.push_back(fmt::format("{}: {} -> {}", name,
                              x.substr(std::min(x.size(), name.size() + 1)),
                              y.substr(std::min(y.size(), name.size() + 1))));
  }
  return out;
}

std::string Sci(double v) {
  return std::isnan(v) ? "-" : fmt::format("{:.3g}", v);
}

std::string TimeCell(double median, const Interval& i) {
  if (std::isnan(median)) return "-";
  if (std::isnan(i.low)) return fmt::format("{:.4g}", median);
  return fmt::format("{:.4g} [{:.4g}, {:.4g}]", median, i.low, i.high);
}

}  // namespace

CompareResult Compare(const std::string& a_path, const std::string& b_path,
                      const std::string& format) {
  if (format != "md" && format != "csv" && format != "json") {
    throw UsageError("unknown format '" + format + "' (known: md, csv, json)");
  }
  const Side a = Read(a_path), b = Read(b_path);
  std::set<std::string> names;
  for (const auto& [n, c] : a.cells) names.insert(n);
  for (const auto& [n, c] : b.cells) names.insert(n);
  std::vector<Row> rows;
  CompareResult out;
  std::vector<std::string> new_cells;
  for (const std::string& name : names) {
    auto ia = a.cells.find(name), ib = b.cells.find(name);
    if (ia == a.cells.end()) {
      new_cells.push_back(name);
      continue;
    }
    Row row;
    row.name = name;
    row.method = ia->second.method;
    const std::vector<Rep>& ra = ia->second.reps;
    row.n_a = static_cast<int>(ra.size());
    row.status_a = Mode(ra, &Rep::status);
    row.verdict_a = Mode(ra, &Rep::verdict);
    row.objective_a = Median(Values(ra, &Rep::objective));
    if (ib == b.cells.end()) {
      row.regressions.push_back("not in B");
      rows.push_back(std::move(row));
      continue;
    }
    const std::vector<Rep>& rb = ib->second.reps;
    row.n_b = static_cast<int>(rb.size());
    row.status_b = Mode(rb, &Rep::status);
    row.verdict_b = Mode(rb, &Rep::verdict);
    row.objective_b = Median(Values(rb, &Rep::objective));
    const bool feasible_a = std::all_of(
        ra.begin(), ra.end(), [](const Rep& r) { return r.feasible; });
    const bool feasible_b = std::all_of(
        rb.begin(), rb.end(), [](const Rep& r) { return r.feasible; });
    // Verdicts (a side without them, an old baseline, is not judged).
    if (!row.verdict_a.empty()) {
      if (row.verdict_a == "success" && row.verdict_b != "success") {
        row.regressions.push_back("verdict success -> " + row.verdict_b +
                                  (row.verdict_b == "infeasible"
                                       ? " (" + Mode(rb, &Rep::parts) + ")"
                                       : ""));
      } else if (row.verdict_a != "success" && row.verdict_b == "success") {
        row.improvements.push_back("verdict " + row.verdict_a + " -> success");
      }
      if (feasible_a && !feasible_b) {
        row.regressions.push_back("feasible -> infeasible (" +
                                  Mode(rb, &Rep::parts) + ")");
      } else if (!feasible_a && feasible_b) {
        row.improvements.push_back("infeasible -> feasible");
      }
    }
    if (Ok(row.status_a) && !Ok(row.status_b)) {
      row.regressions.push_back("status " + row.status_a + " -> " +
                                row.status_b);
    } else if (row.status_a == "solved" && row.status_b == "acceptable") {
      row.regressions.push_back("status solved -> acceptable");
    } else if (!Ok(row.status_a) && Ok(row.status_b)) {
      row.improvements.push_back("status " + row.status_a + " -> " +
                                 row.status_b);
    } else if (row.status_a == "acceptable" && row.status_b == "solved") {
      row.improvements.push_back("status acceptable -> solved");
    }
    double tol = ra.front().objective_tolerance;
    if (!std::isfinite(tol)) tol = 1e-6;
    if (Ok(row.status_a) && std::isfinite(row.objective_a)) {
      if (!(std::abs(row.objective_b - row.objective_a) <=
            tol * std::max(1.0, std::abs(row.objective_a)))) {
        row.drift = true;
        row.regressions.push_back(fmt::format(
            "objective {:.10g} -> {:.10g} (tolerance {:g} relative)",
            row.objective_a, row.objective_b, tol));
      }
    }
    row.rebuilt = Rebuilt(Mode(ra, &Rep::build), Mode(rb, &Rep::build));
    // Repetitions: the same iterations, or a note.
    for (const auto* reps : {&ra, &rb}) {
      std::set<double> its;
      for (double v : Values(*reps, &Rep::iterations)) its.insert(v);
      if (its.size() > 1) {
        row.notes.push_back(fmt::format(
            "iterations differ across the repetitions of {} ({} to {})",
            reps == &ra ? "A" : "B", *its.begin(), *its.rbegin()));
      }
    }
    const std::vector<double> ta = Values(ra, &Rep::solve_time),
                              tb = Values(rb, &Rep::solve_time);
    row.median_a = Median(ta);
    row.median_b = Median(tb);
    row.time_a = MedianInterval(ta);
    row.time_b = MedianInterval(tb);
    row.cpu_a = Median(Values(ra, &Rep::cpu_time));
    row.cpu_b = Median(Values(rb, &Rep::cpu_time));
    if (!ta.empty() && !tb.empty()) row.ratio = MedianRatio(ta, tb);
    if (ta.size() >= 5 && tb.size() >= 5) {
      row.p = MannWhitneyP(ta, tb);
      row.significant = row.p < 0.05;
    }
    rows.push_back(std::move(row));
  }
  for (const Row& r : rows) {
    out.regressions += r.regressions.empty() ? 0 : 1;
  }

  // Per method: successes on each side, the median time ratio, and how many
  // cells are significantly slower or faster.
  struct MethodSummary {
    int cells = 0, success_a = 0, success_b = 0, slower = 0, faster = 0;
    std::vector<double> ratios;
  };
  std::map<std::string, MethodSummary> methods;
  for (const Row& r : rows) {
    MethodSummary& m = methods[r.method];
    ++m.cells;
    m.success_a += r.verdict_a == "success";
    m.success_b += r.verdict_b == "success";
    if (std::isfinite(r.ratio.value)) m.ratios.push_back(r.ratio.value);
    if (r.significant) (r.ratio.value > 1 ? m.slower : m.faster) += 1;
  }

  std::string s;
  if (format == "json") {
    nlohmann::json j;
    j["a"] = a_path;
    j["b"] = b_path;
    j["regressions"] = out.regressions;
    auto num = [](double v) {
      return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
    };
    for (const Row& r : rows) {
      j["cells"].push_back(
          {{"cell", r.name},
           {"method", r.method},
           {"repetitions", {r.n_a, r.n_b}},
           {"status", {r.status_a, r.status_b}},
           {"verdict", {r.verdict_a, r.verdict_b}},
           {"objective", {num(r.objective_a), num(r.objective_b)}},
           {"solve_time_median", {num(r.median_a), num(r.median_b)}},
           {"solve_time_interval",
            {{num(r.time_a.low), num(r.time_a.high)},
             {num(r.time_b.low), num(r.time_b.high)}}},
           {"solve_cpu_time_median", {num(r.cpu_a), num(r.cpu_b)}},
           {"time_ratio", num(r.ratio.value)},
           {"time_ratio_interval",
            {num(r.ratio.interval.low), num(r.ratio.interval.high)}},
           {"mann_whitney_p", num(r.p)},
           {"significant", r.significant},
           {"regressions", r.regressions},
           {"improvements", r.improvements},
           {"rebuilt", r.rebuilt},
           {"notes", r.notes}});
    }
    for (const auto& [m, v] : methods) {
      j["methods"].push_back({{"method", m},
                              {"cells", v.cells},
                              {"successes", {v.success_a, v.success_b}},
                              {"median_time_ratio", num(Median(v.ratios))},
                              {"significantly_slower", v.slower},
                              {"significantly_faster", v.faster}});
    }
    j["new_cells"] = new_cells;
    out.text = j.dump(2) + "\n";
    return out;
  }
  if (format == "csv") {
    s = "cell,method,repetitions_a,repetitions_b,status_a,status_b,verdict_a,"
        "verdict_b,objective_a,objective_b,time_a,time_b,cpu_time_a,"
        "cpu_time_b,time_ratio,ratio_low,ratio_high,p,significant,"
        "regressions,improvements\n";
    auto f = [](double v) {
      return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string();
    };
    for (const Row& r : rows) {
      s += fmt::format(
          "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
          CsvField(r.name), CsvField(r.method), r.n_a, r.n_b, r.status_a,
          r.status_b, r.verdict_a, r.verdict_b, f(r.objective_a),
          f(r.objective_b), f(r.median_a), f(r.median_b), f(r.cpu_a),
          f(r.cpu_b), f(r.ratio.value), f(r.ratio.interval.low),
          f(r.ratio.interval.high), f(r.p), r.significant ? 1 : 0,
          CsvField(fmt::format("{}", fmt::join(r.regressions, "; "))),
          CsvField(fmt::format("{}", fmt::join(r.improvements, "; "))));
    }
    out.text = s;
    return out;
  }
  s += fmt::format(
      "# trajbench compare\n\nA: `{}` ({} cells)  \nB: `{}` ({} "
      "cells)\n\n",
      a_path, a.cells.size(), b_path, b.cells.size());
  s += fmt::format("## Regressions: {}\n\n", out.regressions);
  for (const Row& r : rows) {
    for (const auto& g : r.regressions) s += "- " + r.name + ": " + g + "\n";
  }
  std::string improvements;
  for (const Row& r : rows) {
    for (const auto& g : r.improvements) {
      improvements += "- " + r.name + ": " + g + "\n";
    }
  }
  s += "\n## Improvements (not gated)\n\n" +
       (improvements.empty() ? "none\n" : improvements);
  if (!new_cells.empty()) {
    s += "\n## Cells only in B\n\n";
    for (const auto& n : new_cells) s += "- " + n + "\n";
  }
  s += "\n## Cells\n\nSolve time: median [interval for the median, order "
       "statistics]; ratio B/A of medians [95 % bootstrap interval]; p: "
       "Mann-Whitney U, two-sided, where both sides have 5 or more "
       "repetitions; * significant at 0.05.\n\n"
       "| cell | reps | status | verdict | time A [s] | time B [s] | CPU B/A "
       "| ratio B/A | p | notes |\n|---|---|---|---|---|---|---|---|---|---|\n";
  for (const Row& r : rows) {
    auto change = [](const std::string& x, const std::string& y) {
      return x == y ? x : x + " -> " + (y.empty() ? "-" : y);
    };
    std::string ratio =
        std::isnan(r.ratio.value)
            ? "-"
            : fmt::format("{:.3f} [{:.3f}, {:.3f}]", r.ratio.value,
                          r.ratio.interval.low, r.ratio.interval.high);
    std::vector<std::string> all = r.notes;
    for (const auto& b : r.rebuilt) all.push_back("rebuilt " + b);
    std::string notes = fmt::format("{}", fmt::join(all, "; "));
    s += fmt::format(
        "| {} | {}/{} | {} | {} | {} | {} | {} | {} | {}{} | {} |\n",
        MarkdownCell(r.name), r.n_a, r.n_b, change(r.status_a, r.status_b),
        change(r.verdict_a, r.verdict_b), TimeCell(r.median_a, r.time_a),
        TimeCell(r.median_b, r.time_b),
        std::isfinite(r.cpu_a) && r.cpu_a > 0 && std::isfinite(r.cpu_b)
            ? fmt::format("{:.3f}", r.cpu_b / r.cpu_a)
            : "-",
        ratio, Sci(r.p), r.significant ? " *" : "", MarkdownCell(notes));
  }
  s += "\n## Per method\n\n| method | cells | successes A | successes B | "
       "median time ratio B/A | significantly slower | significantly faster "
       "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& [m, v] : methods) {
    s += fmt::format("| {} | {} | {} | {} | {} | {} | {} |\n", MarkdownCell(m),
                     v.cells, v.success_a, v.success_b,
                     v.ratios.empty() ? std::string("-")
                                      : fmt::format("{:.3f}", Median(v.ratios)),
                     v.slower, v.faster);
  }
  out.text = s;
  return out;
}

}  // namespace trajbench::host
