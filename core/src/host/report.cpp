#include "host/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

#include "host/report_html.h"
#include "host/report_table.h"
#include "host/stats.h"
#include "host/store.h"

namespace trajbench::host {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

double Num(const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>() ? 1 : 0;
  return RealFromJson(v);
}

std::string Str(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_null()) return "";
  return v.dump();
}

std::string Sci(double v) {
  return std::isnan(v) ? "-" : fmt::format("{:.2e}", v);
}

// The verdict the run recorded (verdict.h): nothing here re-decides it.
bool Success(const RunRecord& r) { return Num(r[Field::success]) == 1; }

// The verdict with the failed parts of feasibility, for the tables.
std::string VerdictLabel(const RunRecord& r) {
  std::string v = Str(r[Field::verdict]);
  if (v == "infeasible" && !Str(r[Field::infeasible_parts]).empty()) {
    v += ": " + Str(r[Field::infeasible_parts]);
  }
  return v;
}

// N, and the explicit knots when the grid is not uniform.
std::string GridLabel(const RunRecord& r) {
  const std::string knots = Str(r[Field::knots]);
  if (knots.empty()) return Str(r[Field::intervals]);
  return Str(r[Field::intervals]) + " " + knots;
}

// An instance of the profiles: repetitions of a cell are one instance (their
// median), not several.
std::string Instance(const RunRecord& r) {
  return fmt::format("{}|{}|N={}|seed={}", Str(r[Field::problem_label]),
                     Str(r[Field::problem_params]), GridLabel(r),
                     Str(r[Field::seed]));
}

struct Data {
  std::vector<RunRecord> runs;
  std::vector<nlohmann::json> experiments;
  std::vector<std::string> problems;  // In order of first appearance.
  std::vector<std::string> methods;
  Profile time_profile, iteration_profile;
  // The profiles' costs: per instance and method, the median over
  // repetitions, +inf for a failure.
  std::map<std::string, std::map<std::string, double>> time_cost,
      iteration_cost;
  std::vector<nlohmann::json> summary;
};

std::vector<std::string> CellRow(const RunRecord& r, bool with_seed) {
  double solve = Num(r[Field::solve_time]), cb = Num(r[Field::callback_time]);
  std::string status = Str(r[Field::status]);
  if (!Str(r[Field::status_flag]).empty()) status += " (!)";
  // A refined run's figures are its last pass's: its grid is shown beside
  // the requested one when the refinement changed it.
  std::string grid = GridLabel(r);
  const nlohmann::json& passes = r[Field::refine_passes];
  if (passes.is_array() && passes.size() > 1) {
    grid += " -> " + Str(passes.back()["intervals"]) + " (refined)";
  }
  std::vector<std::string> row = {
      grid,
      Str(r[Field::method]),
      status,
      std::isnan(Num(r[Field::objective]))
          ? "-"
          : fmt::format("{:.8g}", Num(r[Field::objective])),
      Sci(Num(r[Field::objective_gap])),
      Sci(Num(r[Field::defect_max])),
      Sci(Num(r[Field::dense_defect_max])),
      Sci(Num(r[Field::resim_error])),
      Sci(Num(r[Field::continuity_gap])),
      Sci(Num(r[Field::kkt_stationarity])),
      VerdictLabel(r),
      r[Field::iterations].is_null() ? "-" : Str(r[Field::iterations]),
      std::isnan(solve) ? "-" : fmt::format("{:.4f}", solve),
      solve > 0 && !std::isnan(cb) ? fmt::format("{:.1f}", 100 * cb / solve)
                                   : "-"};
  if (with_seed) {
    row.insert(row.begin() + 1,
               Str(r[Field::seed]) + "/" + Str(r[Field::repetition]));
  }
  return row;
}

// The runs of the database that the selection's filter and problem glob
// keep.
std::vector<RunRecord> SelectedRuns(Store& store, const ReportSelection& sel) {
  std::string expression = sel.filter;
  if (!sel.problem.empty()) expression += ",problem=" + sel.problem;
  const CellFilter filter(expression, CellFilter::Over::kRecords);
  std::vector<RunRecord> runs = ReadRuns(store);
  if (filter.empty()) return runs;
  std::vector<RunRecord> kept;
  for (RunRecord& r : runs) {
    if (filter.Matches(r)) kept.push_back(std::move(r));
  }
  return kept;
}

// The summary of a method's runs, over all problems or over one: counts
// per verdict, success rate, the shifted geometric mean of time (failures
// at their time limit) and the median |gap| of the successes.
nlohmann::json Summarize(const std::vector<RunRecord>& all,
                         const std::string& m, const std::string* problem) {
  int runs = 0, ok = 0, skipped = 0;
  std::map<std::string, int> verdicts, parts;
  double log_sum = 0;
  std::vector<double> gaps;
  for (const auto& r : all) {
    if (Str(r[Field::method]) != m) continue;
    if (problem && Str(r[Field::problem_label]) != *problem) continue;
    if (Str(r[Field::status]) == "skipped") {
      ++skipped;
      continue;
    }
    ++runs;
    ++verdicts[Str(r[Field::verdict])];
    if (Str(r[Field::verdict]) == "infeasible") {
      std::stringstream list(Str(r[Field::infeasible_parts]));
      std::string part;
      while (std::getline(list, part, ',')) ++parts[part];
    }
    bool success = Success(r);
    ok += success;
    double t = success ? Num(r[Field::solve_time]) : Num(r[Field::time_limit]);
    if (std::isnan(t)) t = Num(r[Field::time_limit]);
    log_sum += std::log(t + kTimeShift);
    double g = Num(r[Field::objective_gap]);
    if (success && std::isfinite(g)) gaps.push_back(std::abs(g));
  }
  double sgm = runs ? std::exp(log_sum / runs) - kTimeShift : NAN;
  nlohmann::json infeasible_parts = nlohmann::json::object();
  for (const auto& [part, count] : parts) infeasible_parts[part] = count;
  return {{"method", m},
          {"runs", runs},
          {"successes", ok},
          {"local_optima", verdicts["local_optimum"]},
          {"uncertified", verdicts["uncertified"]},
          {"infeasible", verdicts["infeasible"]},
          {"infeasible_parts", infeasible_parts},
          {"failed", verdicts["failed"]},
          {"skipped", skipped},
          {"success_rate", runs ? double(ok) / runs : 0.0},
          {"time_sgm",
           std::isnan(sgm) ? nlohmann::json(nullptr) : nlohmann::json(sgm)},
          {"median_abs_gap", gaps.empty() ? nlohmann::json(nullptr)
                                          : nlohmann::json(Median(gaps))}};
}

Data Collect(const std::string& db, const ReportSelection& sel) {
  Store store(db, StoreMode::kReadOnly);
  Data d;
  d.runs = SelectedRuns(store, sel);
  d.experiments = Query(store,
                        "SELECT id, suite_name, suite_hash, host, cpu, cores, "
                        "compiler, git_revision, jobs, shard, started, ended, "
                        "state FROM experiments ORDER BY id");
  std::set<std::string> seen_p, seen_m;
  for (const auto& r : d.runs) {
    if (seen_p.insert(Str(r[Field::problem_label])).second) {
      d.problems.push_back(Str(r[Field::problem_label]));
    }
    if (seen_m.insert(Str(r[Field::method])).second)
      d.methods.push_back(Str(r[Field::method]));
  }
  std::sort(d.methods.begin(), d.methods.end());
  // Per instance and method, the median over repetitions (a failed
  // repetition counts as infinitely slow).
  std::map<std::string, std::map<std::string, std::vector<double>>> times,
      iterations;
  for (const auto& r : d.runs) {
    if (Str(r[Field::status]) == "skipped") continue;
    bool ok = Success(r);
    times[Instance(r)][Str(r[Field::method])].push_back(
        ok ? Num(r[Field::solve_time]) : kInf);
    iterations[Instance(r)][Str(r[Field::method])].push_back(
        ok ? std::max(1.0, Num(r[Field::iterations])) : kInf);
  }
  auto medians = [](const auto& by_instance) {
    std::map<std::string, std::map<std::string, double>> m;
    for (const auto& [instance, by_method] : by_instance) {
      for (const auto& [method, v] : by_method) {
        m[instance][method] = Median(v);
      }
    }
    return m;
  };
  d.time_cost = medians(times);
  d.iteration_cost = medians(iterations);
  d.time_profile = PerformanceProfile(d.time_cost);
  d.iteration_profile = PerformanceProfile(d.iteration_cost);
  for (const std::string& m : d.methods) {
    d.summary.push_back(Summarize(d.runs, m, nullptr));
  }
  return d;
}

// The initial-guess study (README, "Initial guesses"): per problem,
// transcription and initializer, over seeds and repetitions. Only when the
// runs use more than one initializer.
Table InitializerTable(const Data& d) {
  Table t;
  std::set<std::string> initializers;
  for (const auto& r : d.runs)
    initializers.insert(Str(r[Field::initializer_label]));
  if (initializers.size() < 2) return t;
  t.title =
      "Initial guesses (success: the run's verdict, see the summary; "
      "obstacles against their true geometry; medians over seeds; total "
      "time = initialization + setup + solve; init failures: the "
      "initializer failed, or fell back to the default guess)";
  t.header = {"problem",          "transcription",
              "initializer",      "runs",
              "success rate",     "median objective",
              "median total [s]", "median init [s]",
              "init failures",    "guess clear [m]"};
  std::map<std::tuple<std::string, std::string, std::string>,
           std::vector<const RunRecord*>>
      groups;
  std::vector<std::tuple<std::string, std::string, std::string>> order;
  for (const auto& r : d.runs) {
    if (Str(r[Field::status]) == "skipped") continue;
    auto key = std::make_tuple(Str(r[Field::problem_label]),
                               Str(r[Field::transcription_label]),
                               Str(r[Field::initializer_label]));
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&r);
  }
  for (const auto& key : order) {
    const auto& runs = groups[key];
    std::vector<double> objective, total, init, clearance;
    int successes = 0, failures = 0;
    for (const RunRecord* r : runs) {
      const double tt = Num((*r)[Field::init_time]) +
                        Num((*r)[Field::setup_time]) +
                        Num((*r)[Field::solve_time]);
      if (!std::isnan(tt)) total.push_back(tt);
      if (!std::isnan(Num((*r)[Field::init_time])))
        init.push_back(Num((*r)[Field::init_time]));
      if (!std::isnan(Num((*r)[Field::guess_clearance_min])))
        clearance.push_back(Num((*r)[Field::guess_clearance_min]));
      // Only the initializer's own failures (a timeout or a crash has no
      // init_status, or "ok").
      const std::string init = Str((*r)[Field::init_status]);
      if (init == "failed" || init == "fallback") ++failures;
      if (Success(*r)) {
        ++successes;
        objective.push_back(Num((*r)[Field::objective]));
      }
    }
    auto med = [](const std::vector<double>& v, const char* f) {
      return v.empty() ? std::string("-")
                       : fmt::format(fmt::runtime(f), Median(v));
    };
    t.rows.push_back({std::get<0>(key), std::get<1>(key), std::get<2>(key),
                      std::to_string(runs.size()),
                      fmt::format("{:.0f}%", 100.0 * successes / runs.size()),
                      med(objective, "{:.6g}"), med(total, "{:.3f}"),
                      med(init, "{:.3f}"), std::to_string(failures),
                      med(clearance, "{:.3f}")});
  }
  return t;
}

// Cells with repetitions, aggregated: the median solve time with its
// interval (order statistics, stats.h), the median CPU time, and whether the
// repetitions took the same iterations. Only when some cell has more than
// one repetition.
Table RepetitionTable(const Data& d) {
  Table t;
  std::map<std::string, std::vector<const RunRecord*>> groups;
  std::vector<std::string> order;
  for (const auto& r : d.runs) {
    if (Str(r[Field::status]) == "skipped") continue;
    const std::string key = Instance(r) + "|" + Str(r[Field::method]);
    if (!groups.count(key)) order.push_back(key);
    groups[key].push_back(&r);
  }
  bool any = false;
  for (const auto& [k, g] : groups) any |= g.size() > 1;
  if (!any) return t;
  t.title =
      "Repetitions (solve time: median [interval for the median from order "
      "statistics, 95 % or, below 6 repetitions, [min, max] of coverage "
      "1 - 2^(1-n)]; CPU: median solve CPU time, user + system)";
  t.header = {"problem", "N",         "seed",           "method",
              "reps",    "successes", "solve time [s]", "coverage",
              "CPU [s]", "iterations"};
  for (const std::string& key : order) {
    const auto& g = groups[key];
    std::vector<double> solve, cpu;
    std::set<double> its;
    int successes = 0;
    for (const RunRecord* r : g) {
      if (std::isfinite(Num((*r)[Field::solve_time])))
        solve.push_back(Num((*r)[Field::solve_time]));
      if (std::isfinite(Num((*r)[Field::solve_cpu_time])))
        cpu.push_back(Num((*r)[Field::solve_cpu_time]));
      if (!std::isnan(Num((*r)[Field::iterations])))
        its.insert(Num((*r)[Field::iterations]));
      successes += Success(*r);
    }
    const Interval i = MedianInterval(solve);
    const RunRecord& first = *g.front();
    t.rows.push_back(
        {Str(first[Field::problem_label]), GridLabel(first),
         Str(first[Field::seed]), Str(first[Field::method]),
         std::to_string(g.size()), std::to_string(successes),
         solve.empty()       ? "-"
         : std::isnan(i.low) ? fmt::format("{:.4f}", Median(solve))
                             : fmt::format("{:.4f} [{:.4f}, {:.4f}]",
                                           Median(solve), i.low, i.high),
         std::isnan(i.coverage) ? "-"
                                : fmt::format("{:.1f}%", 100 * i.coverage),
         cpu.empty() ? "-" : fmt::format("{:.4f}", Median(cpu)),
         its.empty()       ? "-"
         : its.size() == 1 ? fmt::format("{}", *its.begin())
                           : fmt::format("differ: {} to {} (!)", *its.begin(),
                                         *its.rbegin())});
  }
  return t;
}

// The passes of every refined run (Field::refine_passes), one row each;
// the run's result is its last pass. Only when some run was refined.
Table RefinementTable(const Data& d) {
  Table t;
  t.title =
      "Mesh refinement (every pass of each refined run, the last one its "
      "result; mesh_error: the largest relative local error over the "
      "grid's intervals; stop: why the refinement ended)";
  t.header = {"problem",   "method",     "pass",      "N",
              "variables", "status",     "objective", "mesh_error",
              "tolerance", "iterations", "time [s]",  "stop"};
  for (const auto& r : d.runs) {
    const nlohmann::json& passes = r[Field::refine_passes];
    if (!passes.is_array()) continue;
    const nlohmann::json& settings = r[Field::refine];
    for (size_t i = 0; i < passes.size(); ++i) {
      const nlohmann::json& p = passes[i];
      const bool last = i + 1 == passes.size();
      t.rows.push_back(
          {Str(r[Field::problem_label]), Str(r[Field::method]), Str(p["pass"]),
           Str(p["intervals"]), Str(p["variables"]), Str(p["status"]),
           fmt::format("{:.10g}", RealFromJson(p["objective"])),
           Sci(RealFromJson(p["mesh_error"])),
           settings.is_object() ? Sci(settings.value("tolerance", NAN)) : "-",
           Str(p["iterations"]), fmt::format("{:.4f}", Num(p["time"])),
           last ? Str(r[Field::refine_stop]) : ""});
    }
  }
  return t;
}

// A field's value in a table: reals to 8 digits, "-" for null.
std::string Shown(const nlohmann::json& v, FieldType type) {
  if (v.is_null()) return "-";
  if (type == FieldType::kReal) return fmt::format("{:.8g}", Num(v));
  if (type == FieldType::kBool) return Num(v) != 0 ? "yes" : "no";
  return Str(v);
}

// The selection's columns as fields: each a field of the run record, and a
// JSON-valued one only where `json_ok`.
std::vector<Field> Columns(const std::vector<std::string>& names,
                           bool json_ok) {
  std::vector<Field> out;
  for (const std::string& n : names) {
    const std::optional<Field> f = FindField(n);
    if (!f) {
      throw UsageError("--columns: unknown field '" + n +
                       "' (the run record's fields: trajbench schema)");
    }
    if (!json_ok && Spec(*f).type == FieldType::kJson) {
      throw UsageError("--columns: '" + n +
                       "' holds JSON: only --format json shows it");
    }
    out.push_back(*f);
  }
  return out;
}

// A label key: lower-case letters and digits, other runs as one '-'.
std::string Slug(const std::string& text) {
  std::string s;
  for (char c : text) {
    if (std::isalnum(static_cast<unsigned char>(c))) {
      s += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    } else if (!s.empty() && s.back() != '-') {
      s += '-';
    }
  }
  while (!s.empty() && s.back() == '-') s.pop_back();
  return s;
}

// The most problems a pivot table holds side by side; more are split over
// several tables, so that each fits a page's width.
constexpr size_t kPivotProblems = 6;

// Method x problem tables of successes (k/n), time (shifted geometric mean,
// as the summary) and median |gap|, the problems' names set vertically.
std::vector<Table> PivotTables(const Data& d) {
  std::vector<Table> tables;
  struct Metric {
    const char* key;
    const char* caption;
  };
  const Metric metrics[] = {
      {"success", "Successes per method and problem (successful runs / runs)"},
      {"time",
       "Solve time per method and problem [s] (shifted geometric mean, shift "
       "0.01 s, failures at the time limit)"},
      {"gap",
       "Median absolute gap to the reference per method and problem (over "
       "the successful runs)"}};
  // One summary per method and problem, for all three metrics.
  std::map<std::pair<std::string, std::string>, nlohmann::json> cells;
  for (const std::string& m : d.methods) {
    for (const std::string& p : d.problems) {
      cells[{m, p}] = Summarize(d.runs, m, &p);
    }
  }
  for (const Metric& metric : metrics) {
    for (size_t first = 0; first < d.problems.size(); first += kPivotProblems) {
      const size_t last = std::min(d.problems.size(), first + kPivotProblems);
      Table t;
      t.title = metric.caption;
      t.label = std::string("pivot-") + metric.key;
      if (d.problems.size() > kPivotProblems) {
        const size_t part = first / kPivotProblems + 1;
        t.title += fmt::format(
            " (part {} of {})", part,
            (d.problems.size() + kPivotProblems - 1) / kPivotProblems);
        t.label += fmt::format("-{}", part);
      }
      t.rotate_header = true;
      t.header = {"method"};
      for (size_t p = first; p < last; ++p) t.header.push_back(d.problems[p]);
      for (const std::string& m : d.methods) {
        std::vector<std::string> row = {m};
        for (size_t p = first; p < last; ++p) {
          const nlohmann::json& s = cells.at({m, d.problems[p]});
          const int runs = s["runs"].get<int>();
          if (runs == 0) {
            row.push_back("-");
          } else if (metric.key[0] == 's') {
            row.push_back(
                fmt::format("{}/{}", s["successes"].get<int>(), runs));
          } else if (metric.key[0] == 't') {
            row.push_back(fmt::format("{:.3g}", Num(s["time_sgm"])));
          } else {
            row.push_back(Sci(Num(s["median_abs_gap"])));
          }
        }
        t.rows.push_back(std::move(row));
      }
      tables.push_back(std::move(t));
    }
  }
  return tables;
}

// The columns of the per-problem tables that LaTeX leaves out by default,
// so that a table fits a page (--columns chooses any).
bool LatexOmits(const std::string& header) {
  return header == "defect_max" || header == "continuity_gap" ||
         header == "KKT stationarity" || header == "eval share [%]" ||
         header == "success rate";  // The summary's successes / runs.
}

// A table without the columns LaTeX leaves out.
void OmitForLatex(Table* t) {
  for (size_t c = t->header.size(); c-- > 0;) {
    if (!LatexOmits(t->header[c])) continue;
    t->header.erase(t->header.begin() + c);
    for (auto& row : t->rows) row.erase(row.begin() + c);
  }
}

// One column for the solver's word and the harness's verdict, for width:
// a failure names the solver's status ("failed: diverged"), and a status
// flag (the solver claimed success on what the harness measures
// infeasible) marks the verdict with (!).
void MergeStatusIntoVerdict(Table* t) {
  const auto at = [&](const char* name) {
    return std::find(t->header.begin(), t->header.end(), name) -
           t->header.begin();
  };
  const size_t status = at("status"), verdict = at("verdict");
  if (status == t->header.size() || verdict == t->header.size()) return;
  const std::string flag = " (!)";
  for (auto& row : t->rows) {
    std::string word = row[status];
    const bool flagged =
        word.size() > flag.size() &&
        word.compare(word.size() - flag.size(), flag.size(), flag) == 0;
    if (flagged) word.resize(word.size() - flag.size());
    if (row[verdict] == "failed") row[verdict] += ": " + word;
    if (flagged) row[verdict] += flag;
  }
  t->header.erase(t->header.begin() + status);
  for (auto& row : t->rows) row.erase(row.begin() + status);
}

// The report's tables. With `latex`, the per-problem tables are the
// compact ones with a legend in their captions, the method x problem pivots
// come first, and every table has a label.
std::vector<Table> Tables(const Data& d, const std::vector<Field>& columns,
                          bool latex) {
  std::vector<Table> tables;
  if (latex) tables = PivotTables(d);
  bool with_seed = false;
  for (const auto& r : d.runs) {
    with_seed |= Num(r[Field::seed]) != 0 || Num(r[Field::repetition]) != 0;
  }
  for (const std::string& p : d.problems) {
    if (!columns.empty()) {
      // The chosen columns after N and method.
      Table t;
      t.title = p;
      t.header = {"N", "method"};
      for (Field f : columns) t.header.push_back(Spec(f).name);
      for (const auto& r : d.runs) {
        if (Str(r[Field::problem_label]) != p) continue;
        std::vector<std::string> row = {GridLabel(r), Str(r[Field::method])};
        for (Field f : columns) row.push_back(Shown(r[f], Spec(f).type));
        t.rows.push_back(std::move(row));
      }
      if (latex) {
        t.label = "problem-" + (Slug(p).empty() ? "unnamed" : Slug(p));
        t.group_column = 1;
      }
      tables.push_back(std::move(t));
      continue;
    }
    Table t;
    t.title = p;
    t.header = {"N",
                "method",
                "status",
                "objective",
                "gap to reference",
                "defect_max",
                "dense_defect_max",
                "resim_error",
                "continuity_gap",
                "KKT stationarity",
                "verdict",
                "iterations",
                "solve [s]",
                "eval share [%]"};
    if (with_seed) t.header.insert(t.header.begin() + 1, "seed/rep");
    bool flagged = false;
    for (const auto& r : d.runs) {
      if (Str(r[Field::problem_label]) != p) continue;
      t.rows.push_back(CellRow(r, with_seed));
      flagged |= !Str(r[Field::status_flag]).empty();
    }
    if (latex) {
      OmitForLatex(&t);
      MergeStatusIntoVerdict(&t);
      t.title = "Problem " + p +
                ": every run (gap to the reference; dense defect and "
                "re-simulation error as the harness measures them between "
                "the knots; solve time in seconds)";
      if (flagged) {
        t.title +=
            ". (!): the solver claimed success on a trajectory the harness "
            "measures infeasible";
      }
      t.label = "problem-" + (Slug(p).empty() ? "unnamed" : Slug(p));
      t.group_column = with_seed ? 2 : 1;
    }
    tables.push_back(std::move(t));
  }
  Table s;
  s.title = fmt::format(
      "Summary per method (success: solved or acceptable, feasible in "
      "every part, KKT-certified and, where the suite sets a gap tolerance, "
      "within it of the reference; local optima are certified and feasible "
      "beyond the gap tolerance; infeasible lists the failing parts; time: "
      "shifted geometric mean, shift {} s, failures at the time limit)",
      kTimeShift);
  s.label = "summary";
  s.header = {"method",          "runs",         "successes",
              "success rate",    "local optima", "uncertified",
              "infeasible",      "failed",       "time sgm [s]",
              "median abs(gap)", "skipped"};
  for (const auto& m : d.summary) {
    std::string infeasible = Str(m["infeasible"]);
    std::vector<std::string> parts;
    for (const auto& [part, count] : m["infeasible_parts"].items()) {
      parts.push_back(fmt::format("{} {}", part, count.get<int>()));
    }
    if (!parts.empty()) {
      infeasible += " (" + fmt::format("{}", fmt::join(parts, ", ")) + ")";
    }
    s.rows.push_back(
        {Str(m["method"]), Str(m["runs"]), Str(m["successes"]),
         fmt::format("{:.0f}%", 100 * m["success_rate"].get<double>()),
         Str(m["local_optima"]), Str(m["uncertified"]), infeasible,
         Str(m["failed"]),
         m["time_sgm"].is_null()
             ? "-"
             : fmt::format("{:.4f}", m["time_sgm"].get<double>()),
         m["median_abs_gap"].is_null() ? "-"
                                       : Sci(m["median_abs_gap"].get<double>()),
         Str(m["skipped"])});
  }
  if (latex) {
    OmitForLatex(&s);
    s.rotate_header = true;  // Narrow counts under long names.
  }
  tables.push_back(std::move(s));
  if (Table t = RepetitionTable(d); !t.rows.empty()) {
    t.label = "repetitions";
    tables.push_back(std::move(t));
  }
  if (Table t = InitializerTable(d); !t.rows.empty()) {
    t.label = "initializers";
    tables.push_back(std::move(t));
  }
  if (Table t = RefinementTable(d); !t.rows.empty()) {
    t.label = "refinement";
    tables.push_back(std::move(t));
  }
  for (const auto* prof : {&d.time_profile, &d.iteration_profile}) {
    Table t;
    t.title = fmt::format(
        "Performance profile, {} ({} instances): share of instances solved "
        "within tau times the best method",
        prof == &d.time_profile ? "solve time" : "iterations", prof->instances);
    t.label = prof == &d.time_profile ? "profile-time" : "profile-iterations";
    t.header = {"method"};
    for (double tau : prof->taus)
      t.header.push_back(fmt::format("tau = {:g}", tau));
    for (size_t m = 0; m < prof->methods.size(); ++m) {
      std::vector<std::string> row = {prof->methods[m]};
      for (double v : prof->rho[m]) row.push_back(fmt::format("{:.2f}", v));
      t.rows.push_back(std::move(row));
    }
    tables.push_back(std::move(t));
  }
  if (latex) {
    // One initial guess for every run: the method's labels leave it out
    // and the captions say it once.
    std::set<std::string> initializers;
    for (const auto& r : d.runs)
      initializers.insert(Str(r[Field::initializer_label]));
    if (initializers.size() == 1) {
      const std::string suffix = "/" + *initializers.begin();
      for (Table& t : tables) {
        bool shortened = false;
        for (size_t c = 0; c < t.header.size(); ++c) {
          if (t.header[c] != "method") continue;
          for (auto& row : t.rows) {
            std::string& m = row[c];
            if (m.size() > suffix.size() &&
                m.compare(m.size() - suffix.size(), suffix.size(), suffix) ==
                    0) {
              m.resize(m.size() - suffix.size());
              shortened = true;
            }
          }
        }
        if (shortened) {
          t.title +=
              "; every run from the initial guess " + *initializers.begin();
        }
      }
    }
    // Labels unique in the report: a repeated key (problems whose names
    // differ only in punctuation) gets -2, -3, ...
    std::map<std::string, int> seen;
    for (Table& t : tables) {
      if (t.label.empty()) continue;
      const int n = ++seen[t.label];
      if (n > 1) t.label += fmt::format("-{}", n);
    }
    // Tables of methods: the transcription heads a group of rows, the
    // solver fills the column (half a method's width).
    for (Table& t : tables) {
      if (t.group_column >= 0 || t.header.empty() || t.header[0] != "method")
        continue;
      t.header[0] = "solver";
      t.header.insert(t.header.begin(), "transcription");
      for (auto& row : t.rows) {
        const size_t slash = row[0].find('/');
        row.insert(row.begin(), row[0].substr(0, slash));
        row[1] = slash == std::string::npos ? "" : row[1].substr(slash + 1);
      }
      t.group_column = 0;
    }
  }
  return tables;
}

std::string Preamble(const Data& d, const std::string& comment) {
  std::string s;
  bool concurrent = false;
  for (const auto& r : d.runs) concurrent |= Num(r[Field::concurrent]) == 1;
  for (const auto& e : d.experiments) {
    s += fmt::format(
        "{}experiment {}: suite {} ({}), {}, {} on {}, git {}, "
        "{} jobs{}, {}\n",
        comment, Str(e["id"]), Str(e["suite_name"]), Str(e["suite_hash"]),
        Str(e["state"]), Str(e["started"]), Str(e["host"]),
        Str(e["git_revision"]), Str(e["jobs"]),
        Str(e["shard"]).empty() ? "" : ", shard " + Str(e["shard"]),
        Str(e["cpu"]));
  }
  if (concurrent) {
    s += comment +
         "timings were taken with several runs in parallel: indicative only\n";
  }
  return s;
}

}  // namespace

std::string MarkdownCell(const std::string& text) {
  std::string s;
  for (char c : text) {
    if (c == '|') s.push_back('\\');
    s.push_back(c == '\n' || c == '\r' ? ' ' : c);
  }
  return s;
}

std::string CsvField(const std::string& f) {
  if (f.find_first_of(",\"\n") == std::string::npos) return f;
  std::string s = "\"";
  for (char c : f) s += c == '"' ? std::string("\"\"") : std::string(1, c);
  return s + "\"";
}

namespace {

// A value as a CSV cell: flags as 0 and 1 (as the database holds them),
// infinities as inf and -inf, null as the empty cell.
std::string CsvValue(const nlohmann::json& v) {
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  if (v.is_number_float() && std::isinf(v.get<double>())) {
    return RealToJson(v.get<double>()).get<std::string>();
  }
  return CsvField(Str(v));
}

// The per-iteration histories, one row per record (SCHEMA.md's iterations
// table), or the trajectories in long form: one row per knot and variable.
std::string CsvTable(const std::string& db, const std::string& table,
                     const ReportSelection& sel) {
  Store store(db, StoreMode::kReadOnly);
  std::set<std::string> keys;
  for (const RunRecord& r : SelectedRuns(store, sel)) {
    keys.insert(Str(r[Field::run_key]));
  }
  std::string s;
  if (table == "iterations") {
    s = "run_key,step";
    for (const std::string& c : HistoryColumns()) {
      s += ',';
      s += c;
    }
    s += "\n";
    for (const nlohmann::json& row :
         Query(store, "SELECT * FROM iterations ORDER BY run_key, step")) {
      if (!keys.count(Str(row["run_key"]))) continue;
      s += CsvValue(row["run_key"]);
      s += ',';
      s += CsvValue(row["step"]);
      for (const std::string& c : HistoryColumns()) {
        s += ',';
        s += CsvValue(row[c]);
      }
      s += "\n";
    }
    return s;
  }
  s = "run_key,knot,t,kind,name,value\n";
  for (const nlohmann::json& row :
       Query(store, "SELECT * FROM trajectories ORDER BY run_key")) {
    if (!keys.count(Str(row["run_key"]))) continue;
    const std::string key = CsvField(Str(row["run_key"]));
    auto array = [&](const char* column) {
      return nlohmann::json::parse(Str(row[column]), nullptr, false);
    };
    const nlohmann::json t = array("t"), x = array("x"), u = array("u"),
                         xn = array("state_names"), un = array("control_names");
    const size_t nx = row["nx"].get<size_t>(), nu = row["nu"].get<size_t>();
    if (!t.is_array() || !x.is_array() || !u.is_array() ||
        x.size() != t.size() * nx || u.size() != t.size() * nu) {
      throw std::runtime_error("'" + db + "': the trajectory of run " + key +
                               " is malformed");
    }
    auto name = [](const nlohmann::json& names, size_t i, const char* kind) {
      return names.is_array() && i < names.size() && names[i].is_string()
                 ? names[i].get<std::string>()
                 : fmt::format("{}{}", kind, i);
    };
    for (size_t k = 0; k < t.size(); ++k) {
      for (size_t i = 0; i < nx + nu; ++i) {
        const bool state = i < nx;
        const size_t j = state ? i : i - nx;
        s += fmt::format("{},{},{},{},{},{}\n", key, k, CsvValue(t[k]),
                         state ? "state" : "control",
                         CsvField(state ? name(xn, j, "x") : name(un, j, "u")),
                         CsvValue(state ? x[k * nx + j] : u[k * nu + j]));
      }
    }
  }
  return s;
}

}  // namespace

namespace {

// A number for the page: 6 significant digits (the charts' resolution),
// null for NaN and infinities (JSON has neither).
nlohmann::json Rounded(double v) {
  if (!std::isfinite(v)) return nullptr;
  // strtod, not stod: a subnormal is out of stod's range (it throws).
  return std::strtod(fmt::format("{:.6g}", v).c_str(), nullptr);
}

nlohmann::json RoundedArray(const nlohmann::json& values) {
  nlohmann::json out = nlohmann::json::array();
  if (!values.is_array()) return out;
  for (const auto& v : values) out.push_back(Rounded(Num(v)));
  return out;
}

// The most history records per run the page holds: longer histories are
// thinned evenly (their first and last records kept).
constexpr size_t kPageHistory = 400;

// What the HTML page draws (report_html.h): the report's tables, one
// record per run for the charts, the profiles' costs, the histories of the
// selected runs, and per problem and method the trajectory of its best run
// (the finest grid among its successes, else among its converged runs,
// else among all that returned one).
nlohmann::json PagePayload(const std::string& db, const Data& d,
                           const std::vector<Table>& tables) {
  nlohmann::json page;
  page["db"] = db;
  std::vector<std::string> preamble;
  {
    std::stringstream lines(Preamble(d, ""));
    std::string line;
    while (std::getline(lines, line)) preamble.push_back(line);
  }
  page["preamble"] = preamble;
  page["tables"] = nlohmann::json::array();
  std::set<std::string> problems(d.problems.begin(), d.problems.end());
  for (const Table& t : tables) {
    page["tables"].push_back({{"title", t.title},
                              {"label", t.label},
                              {"header", t.header},
                              {"rows", t.rows},
                              {"problem", problems.count(t.title) != 0}});
  }
  page["runs"] = nlohmann::json::array();
  for (const RunRecord& r : d.runs) {
    page["runs"].push_back(
        {{"key", Str(r[Field::run_key])},
         {"problem", Str(r[Field::problem_label])},
         {"method", Str(r[Field::method])},
         {"N", r[Field::intervals]},
         {"seed", r[Field::seed]},
         {"repetition", r[Field::repetition]},
         {"status", Str(r[Field::status])},
         {"verdict", Str(r[Field::verdict])},
         {"success", Success(r)},
         {"gap", Rounded(Num(r[Field::objective_gap]))},
         {"dense_defect", Rounded(Num(r[Field::dense_defect_max]))},
         {"resim", Rounded(Num(r[Field::resim_error]))},
         {"iterations", r[Field::iterations]},
         {"solve_time", Rounded(Num(r[Field::solve_time]))}});
  }
  auto costs = [](const auto& by_instance) {
    nlohmann::json j = nlohmann::json::object();
    for (const auto& [instance, by_method] : by_instance) {
      for (const auto& [method, c] : by_method) {
        j[instance][method] = Rounded(c);  // A failure: null.
      }
    }
    return j;
  };
  page["profiles"] = {{"time", costs(d.time_cost)},
                      {"iterations", costs(d.iteration_cost)}};

  Store store(db, StoreMode::kReadOnly);
  std::set<std::string> keys;
  for (const RunRecord& r : d.runs) keys.insert(Str(r[Field::run_key]));
  page["history_columns"] = HistoryColumns();
  nlohmann::json histories = nlohmann::json::object();
  {
    std::map<std::string, std::vector<nlohmann::json>> rows;
    for (nlohmann::json& row :
         Query(store, "SELECT * FROM iterations ORDER BY run_key, step")) {
      const std::string key = Str(row["run_key"]);
      if (keys.count(key)) rows[key].push_back(std::move(row));
    }
    for (const auto& [key, list] : rows) {
      const size_t n = list.size();
      const size_t stride = (n + kPageHistory - 1) / kPageHistory;
      nlohmann::json h = nlohmann::json::array();
      for (size_t i = 0; i < n; ++i) {
        if (i % stride != 0 && i + 1 != n) continue;
        nlohmann::json record = nlohmann::json::array();
        for (const std::string& c : HistoryColumns()) {
          record.push_back(Rounded(Num(list[i][c])));
        }
        h.push_back(std::move(record));
      }
      histories[key] = std::move(h);
    }
  }
  page["histories"] = std::move(histories);

  // The best run per problem and method, by (success, converged, N),
  // among the runs that stored a trajectory (a merged database may hold
  // runs made with --no-trajectories).
  std::set<std::string> stored;
  for (const nlohmann::json& row :
       Query(store, "SELECT run_key FROM trajectories")) {
    stored.insert(Str(row["run_key"]));
  }
  std::map<std::pair<std::string, std::string>,
           std::pair<std::tuple<bool, bool, double>, std::string>>
      best;
  for (const RunRecord& r : d.runs) {
    const std::string status = Str(r[Field::status]);
    if (status == "skipped" || !stored.count(Str(r[Field::run_key]))) continue;
    const std::tuple<bool, bool, double> rank = {
        Success(r), status == "solved" || status == "acceptable",
        Num(r[Field::intervals])};
    auto [it, fresh] =
        best.try_emplace({Str(r[Field::problem_label]), Str(r[Field::method])},
                         rank, Str(r[Field::run_key]));
    if (!fresh && rank > it->second.first) {
      it->second = {rank, Str(r[Field::run_key])};
    }
  }
  std::set<std::string> shown;
  for (const auto& [cell, chosen] : best) shown.insert(chosen.second);
  nlohmann::json trajectories = nlohmann::json::object();
  for (const nlohmann::json& row :
       Query(store, "SELECT * FROM trajectories ORDER BY run_key")) {
    const std::string key = Str(row["run_key"]);
    if (!shown.count(key)) continue;
    nlohmann::json t = {{"nx", row["nx"]}, {"nu", row["nu"]}};
    for (const char* c : {"t", "x", "u", "dense_t", "dense_x", "dense_u",
                          "analytic_x", "analytic_u"}) {
      t[c] = RoundedArray(
          nlohmann::json::parse(Str(row[c]), nullptr, false, true));
    }
    for (const char* c : {"state_names", "control_names", "bounds"}) {
      t[c] = nlohmann::json::parse(Str(row[c]), nullptr, false, true);
      if (t[c].is_discarded()) t[c] = nullptr;
    }
    trajectories[key] = std::move(t);
  }
  page["trajectories"] = std::move(trajectories);
  return page;
}

}  // namespace

const std::vector<double>& ProfileTaus() {
  static const std::vector<double> taus = {1, 1.25, 1.5, 2, 3, 5, 10, 100};
  return taus;
}

Profile PerformanceProfile(
    const std::map<std::string, std::map<std::string, double>>& cost) {
  Profile p;
  std::set<std::string> methods;
  for (const auto& [inst, by_method] : cost) {
    for (const auto& [m, c] : by_method) methods.insert(m);
  }
  p.methods.assign(methods.begin(), methods.end());
  p.taus = ProfileTaus();
  p.rho.assign(p.methods.size(), std::vector<double>(p.taus.size(), 0.0));
  p.instances = static_cast<int>(cost.size());
  if (cost.empty()) return p;
  for (const auto& [inst, by_method] : cost) {
    double best = kInf;
    for (const auto& [m, c] : by_method) {
      if (std::isfinite(c)) best = std::min(best, c);
    }
    for (size_t i = 0; i < p.methods.size(); ++i) {
      auto it = by_method.find(p.methods[i]);
      if (it == by_method.end() || !std::isfinite(it->second) ||
          !std::isfinite(best)) {
        continue;  // A method not run or failed on p never counts.
      }
      // Zero costs (a run timed at 0) tie with the best.
      double ratio = best > 0 ? it->second / best : 1.0;
      for (size_t k = 0; k < p.taus.size(); ++k) {
        if (ratio <= p.taus[k] * (1 + 1e-12)) p.rho[i][k] += 1;
      }
    }
  }
  for (auto& row : p.rho) {
    for (double& v : row) v /= p.instances;
  }
  return p;
}

std::string Report(const std::string& db, const std::string& format,
                   const std::string& table, const ReportSelection& selection) {
  if (format != "md" && format != "csv" && format != "json" &&
      format != "latex" && format != "html") {
    throw UsageError("unknown format '" + format +
                     "' (known: md, csv, json, latex, html)");
  }
  if (table != "runs") {
    if (table != "iterations" && table != "trajectories") {
      throw UsageError("unknown table '" + table +
                       "' (known: runs, iterations, trajectories)");
    }
    if (format != "csv") {
      throw UsageError("--table " + table +
                       " is a CSV table: give "
                       "--format csv");
    }
    return CsvTable(db, table, selection);
  }
  const std::vector<Field> columns =
      Columns(selection.columns, format == "json");
  Data d = Collect(db, selection);
  if (format == "json") {
    auto profile = [](const Profile& p) {
      nlohmann::json j = {{"taus", p.taus}, {"instances", p.instances}};
      for (size_t i = 0; i < p.methods.size(); ++i)
        j["rho"][p.methods[i]] = p.rho[i];
      return j;
    };
    nlohmann::json runs = nlohmann::json::array();
    for (const RunRecord& r : d.runs) {
      nlohmann::json all =
          FieldsToJson(r, {FieldOrigin::kSpec, FieldOrigin::kCell,
                           FieldOrigin::kRun, FieldOrigin::kProcess});
      if (columns.empty()) {
        runs.push_back(std::move(all));
        continue;
      }
      nlohmann::json j = nlohmann::json::object();
      for (Field f : columns) j[Spec(f).name] = all[Spec(f).name];
      runs.push_back(std::move(j));
    }
    nlohmann::json j = {{"experiments", d.experiments},
                        {"runs", runs},
                        {"summary", d.summary},
                        {"profiles",
                         {{"time", profile(d.time_profile)},
                          {"iterations", profile(d.iteration_profile)}}}};
    return j.dump(2) + "\n";
  }
  if (format == "csv") {
    // Tidy: one row per run, one column per scalar field of the run record
    // (record.h), in the record's order; the JSON-valued fields are left
    // out (their scalars are fields of their own, or in the JSON report).
    std::vector<Field> cols = columns;
    if (cols.empty()) {
      for (const FieldSpec& f : RunFields()) {
        if (f.type != FieldType::kJson) cols.push_back(f.field);
      }
    }
    std::string s;
    for (size_t i = 0; i < cols.size(); ++i) {
      if (i) s += ",";
      s += Spec(cols[i]).name;
    }
    s += "\n";
    for (const auto& r : d.runs) {
      for (size_t i = 0; i < cols.size(); ++i) {
        if (i) s += ",";
        s += CsvValue(r[cols[i]]);
      }
      s += "\n";
    }
    return s;
  }
  if (format == "html") {
    return HtmlPage(PagePayload(db, d, Tables(d, columns, false)));
  }
  std::string s;
  if (format == "md") {
    s = "## trajbench report: " + db + "\n\n" + Preamble(d, "- ") + "\n";
    for (const Table& t : Tables(d, columns, false)) s += Markdown(t);
  } else {
    s = "% trajbench report: " + db +
        "\n% For a document's body (\\input); its preamble needs\n"
        "% \\usepackage{array,booktabs,graphicx,siunitx}\n" +
        Preamble(d, "% ") + "\n";
    for (const Table& t : Tables(d, columns, true)) s += Latex(t);
  }
  return s;
}

}  // namespace trajbench::host
