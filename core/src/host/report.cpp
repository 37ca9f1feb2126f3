#include "host/report.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <stdexcept>
#include <tuple>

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

struct Table {
  std::string title;
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
};

std::string Markdown(const Table& t) {
  std::string s = "### " + t.title + "\n\n|";
  for (const auto& h : t.header) s += " " + h + " |";
  s += "\n|";
  for (size_t i = 0; i < t.header.size(); ++i) s += "---|";
  s += "\n";
  for (const auto& r : t.rows) {
    s += "|";
    for (const auto& c : r) {
      // Appended piece by piece: GCC 12 warns (-Wrestrict, a false
      // positive) on " " + std::string here.
      s += ' ';
      s += MarkdownCell(c);
      s += " |";
    }
    s += "\n";
  }
  return s + "\n";
}

// Every character TeX treats specially, and line breaks (which would end
// a table row), so that no label can inject code into a report.
std::string LatexEscape(const std::string& in) {
  std::string s;
  for (char c : in) {
    switch (c) {
      case '_':
      case '%':
      case '&':
      case '#':
      case '$':
      case '{':
      case '}':
        s += '\\';
        s += c;
        break;
      case '\\':
        s += "\\textbackslash{}";
        break;
      case '~':
        s += "\\textasciitilde{}";
        break;
      case '^':
        s += "\\textasciicircum{}";
        break;
      case '\n':
      case '\r':
        s += ' ';
        break;
      default:
        s += c;
    }
  }
  return s;
}

std::string Latex(const Table& t) {
  std::string s = "% " + LatexEscape(t.title) + "\n\\begin{tabular}{" +
                  std::string(t.header.size(), 'l') + "}\n\\hline\n";
  for (size_t i = 0; i < t.header.size(); ++i) {
    {
      if (i) s += " & ";
      s += LatexEscape(t.header[i]);
    }
  }
  s += " \\\\\n\\hline\n";
  for (const auto& r : t.rows) {
    for (size_t i = 0; i < r.size(); ++i) {
      if (i) s += " & ";
      s += LatexEscape(r[i]);
    }
    s += " \\\\\n";
  }
  return s + "\\hline\n\\end{tabular}\n\n";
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
  d.time_profile = PerformanceProfile(medians(times));
  d.iteration_profile = PerformanceProfile(medians(iterations));
  for (const std::string& m : d.methods) {
    int runs = 0, ok = 0, skipped = 0;
    std::map<std::string, int> verdicts, parts;
    double log_sum = 0;
    std::vector<double> gaps;
    for (const auto& r : d.runs) {
      if (Str(r[Field::method]) != m) continue;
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
      double t =
          success ? Num(r[Field::solve_time]) : Num(r[Field::time_limit]);
      if (std::isnan(t)) t = Num(r[Field::time_limit]);
      log_sum += std::log(t + kTimeShift);
      double g = Num(r[Field::objective_gap]);
      if (success && std::isfinite(g)) gaps.push_back(std::abs(g));
    }
    double sgm = runs ? std::exp(log_sum / runs) - kTimeShift : NAN;
    nlohmann::json infeasible_parts = nlohmann::json::object();
    for (const auto& [part, count] : parts) infeasible_parts[part] = count;
    d.summary.push_back(
        {{"method", m},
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
                                         : nlohmann::json(Median(gaps))}});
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

std::vector<Table> Tables(const Data& d, const std::vector<Field>& columns) {
  std::vector<Table> tables;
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
    for (const auto& r : d.runs) {
      if (Str(r[Field::problem_label]) == p)
        t.rows.push_back(CellRow(r, with_seed));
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
  tables.push_back(std::move(s));
  if (Table t = RepetitionTable(d); !t.rows.empty()) {
    tables.push_back(std::move(t));
  }
  if (Table t = InitializerTable(d); !t.rows.empty()) {
    tables.push_back(std::move(t));
  }
  if (Table t = RefinementTable(d); !t.rows.empty()) {
    tables.push_back(std::move(t));
  }
  for (const auto* prof : {&d.time_profile, &d.iteration_profile}) {
    Table t;
    t.title = fmt::format(
        "Performance profile, {} ({} instances): share of instances solved "
        "within tau times the best method",
        prof == &d.time_profile ? "solve time" : "iterations", prof->instances);
    t.header = {"method"};
    for (double tau : prof->taus)
      t.header.push_back(fmt::format("tau={:g}", tau));
    for (size_t m = 0; m < prof->methods.size(); ++m) {
      std::vector<std::string> row = {prof->methods[m]};
      for (double v : prof->rho[m]) row.push_back(fmt::format("{:.2f}", v));
      t.rows.push_back(std::move(row));
    }
    tables.push_back(std::move(t));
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
      format != "latex") {
    throw UsageError("unknown format '" + format +
                     "' (known: md, csv, json, latex)");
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
  std::string s;
  if (format == "md") {
    s = "## trajbench report: " + db + "\n\n" + Preamble(d, "- ") + "\n";
    for (const Table& t : Tables(d, columns)) s += Markdown(t);
  } else {
    s = Preamble(d, "% ");
    for (const Table& t : Tables(d, columns)) s += Latex(t);
  }
  return s;
}

}  // namespace trajbench::host
