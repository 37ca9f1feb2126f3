// Reports from a results database: per problem a table of the cells, a
// summary per method, and Dolan-Moré performance profiles for solve time and
// iterations (Dolan & Moré 2002, "Benchmarking optimization software with
// performance profiles", Math. Program. 91).
//
// Success: the verdict each run recorded (verdict.h). Shifted geometric mean
// of time: exp(mean(log(t + s))) - s with s = kTimeShift, failed runs
// counted at their time limit. Profiles: for each instance p (problem with
// its parameters, N, seed; repetitions are one instance, their median) and
// method m, r(p, m) = t(p, m) / min over methods of t(p, ·), infinite when m
// failed; rho_m(tau) = share of instances with r(p, m) <= tau.
#ifndef TRAJBENCH_HOST_REPORT_H_
#define TRAJBENCH_HOST_REPORT_H_

#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace trajbench::host {

inline constexpr double kTimeShift = 0.01;  // Seconds.

// The tau values at which profile tables are given.
const std::vector<double>& ProfileTaus();

// rho_m(tau) for every method (rows) and tau (ProfileTaus()), from a cost
// per (instance, method), +inf or NaN for a failure. Methods and instances
// are the keys of the maps.
struct Profile {
  std::vector<std::string> methods;
  std::vector<double> taus;
  std::vector<std::vector<double>> rho;  // [method][tau]
  int instances = 0;
};
Profile PerformanceProfile(
    const std::map<std::string, std::map<std::string, double>>& cost);

// A Markdown table cell: '|' escaped, line breaks as spaces.
std::string MarkdownCell(const std::string& text);

// A CSV field, quoted (RFC 4180) when it holds a comma, a quote or a
// newline.
std::string CsvField(const std::string& field);

// Which runs a report covers and what it shows of them.
struct ReportSelection {
  // A CellFilter expression over the run records (cell.h, Over::kRecords),
  // or empty for every run.
  std::string filter;
  // A glob on the problem's name (the term problem=GLOB), or empty.
  std::string problem;
  // Fields of the run record (`trajbench schema`): with csv the runs'
  // columns in this order, with json their objects' fields, with md and
  // latex the per-problem tables' columns after N and method. Empty: the
  // default columns.
  std::vector<std::string> columns;
};

// Reads the database and renders a report of the selected runs: format md,
// csv, json or latex. `table` runs (the default: the summary tables, or
// with csv one row per run and one column per scalar field of the run
// record), or with csv the iterations (one row per history record) or the
// trajectories (one row per knot and variable: run_key, knot, t, kind,
// name, value) of the selected runs. Throws UsageError for an unknown
// format, table, filter field or column (naming it), a table without csv,
// or a JSON-valued column in csv; std::runtime_error for an unreadable
// database.
std::string Report(const std::string& db, const std::string& format,
                   const std::string& table = "runs",
                   const ReportSelection& selection = {});

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_REPORT_H_
