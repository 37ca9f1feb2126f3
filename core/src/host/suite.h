// Suites: a YAML file that describes a matrix of runs, expanded into cells.
//
// Schema (README.md, section "Suites"; every key is checked, an unknown one
// is an error):
//
//   name: quick                       # optional; default: the file's stem
//   description: ...                  # optional
//   problems:                         # required, non-empty list of
//     - set: quick                    #   a problem set (problems/sets/*.yaml)
//     - problem: cartpole             #   or one problem
//       label: heavy-pole             #     optional
//       params: {m_pole: 0.5}         #     the problem's options
//       intervals: [25, 50]           #     optional: N or a list of N
//   transcriptions: [hermite-simpson] # required: names, {name, label,
//   solvers:                          #   options}, or the word `all`
//     - ipopt
//     - {name: ipopt, label: ipopt-adaptive, options: {mu_strategy: adaptive}}
//   initializers: [linear]            # optional, default [linear]
//   grids: [10, 20, [0, 0.1, 0.5, 1]]  # optional: N (uniform) or explicit
//                                     #   normalized knots (see Grid below)
//   seeds: [0, 1]                     # optional, default [0]
//   initializer_fallback: false       # optional: on an initializer failure
//                                     #   solve from the problem's default
//                                     #   guess (recorded) instead of failing
//   repetitions: 1                    # optional, default 1
//   exclude:                          # optional: cells matching every field
//     - {problem: cartpole, solver: nlopt*}   # of an entry are left out
//   limits: {time: 60, memory_mb: 4096, grace: 2, threads: 1}
//   tolerances: {optimality: 1e-8, feasibility: 1e-9, max_iterations: 3000,
//                metric_feasibility: 1e-6, continuity: 1e-4,
//                resimulation: 1e-2, gap: 1e-3, objective: 1e-6}
//
// Grid: an inline problem's `intervals` win, then the suite's `grids`, then
// the set entry's `intervals`, then the problem's default grid.
//
// Every error is a SuiteError (a UsageError: exit code 2) whose message
// starts with "FILE:LINE:COLUMN: key 'KEY': ".
#ifndef TRAJBENCH_HOST_SUITE_H_
#define TRAJBENCH_HOST_SUITE_H_

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/loader.h"
#include "host/run.h"

namespace trajbench::host {

class SuiteError : public UsageError {
 public:
  using UsageError::UsageError;
};

// One variant of a plugin: its name, a label for tables, and its options.
struct PluginChoice {
  std::string name;
  std::string label;
  OptionList options;  // The plugin's own keys (no "plugin." prefix).
};

// One cell of the matrix: everything a run depends on.
struct Cell {
  std::string problem_set;  // The set it came from, or empty.
  PluginChoice problem;     // options = the problem's parameters.
  PluginChoice transcription;
  PluginChoice solver;
  PluginChoice initializer;
  int intervals = 0;  // Resolved: never 0.
  // Explicit normalized knots (then intervals = knots.size() - 1), or empty
  // for a uniform grid of `intervals`.
  std::vector<double> knots;
  int seed = 0;
  int repetition = 0;  // 0-based.
  // The suite's initializer_fallback (RunSpec::init_fallback).
  bool init_fallback = false;
  SolveSettings settings;
  double metric_feasibility_tolerance = 1e-6;
  // MetricOptions::continuity_tolerance and resimulation_tolerance
  // (tolerances.continuity, tolerances.resimulation).
  double continuity_tolerance = MetricOptions{}.continuity_tolerance;
  double resimulation_tolerance = MetricOptions{}.resimulation_tolerance;
  // RunSpec::gap_tolerance (tolerances.gap); NaN: not judged.
  double gap_tolerance = NAN;
  double time_limit = 60;      // Wall seconds, enforced by the parent.
  double grace = 2;            // Seconds between SIGTERM and SIGKILL.
  double memory_limit_mb = 0;  // RLIMIT_AS of the worker; 0 = none.
  // BLAS and OpenMP threads of the worker (limits.threads), pinned through
  // the environment before its plugins load (PinLinearAlgebraThreads).
  int threads = 1;
  // Relative objective tolerance for the CI baseline (not part of the key).
  double objective_tolerance = 1e-6;
  // Why the cell cannot run (capabilities), or empty.
  std::string skip_reason;
  // The builds the cell runs with: "name@version#build_id;" for its
  // problem, transcription, solver and initializer, then "host#build_id"
  // (PluginRecord::build_id, HostBuildId). Part of the key: a rebuilt
  // plugin's cells are new cells.
  std::string build;
  std::string key;  // RunKey(*this).

  // The method, as tables show it: "transcription/solver/initializer" labels.
  std::string Method() const;
  RunSpec ToRunSpec() const;
  nlohmann::json ToJson() const;
  static Cell FromJson(const nlohmann::json& j);
};

// The stable key of a cell: 16 hex digits of a 64-bit FNV-1a hash of the
// canonical JSON of every parameter that can change the result or its
// verdict (plugins with their versions and builds, the host's build,
// options sorted by key, N, seed, repetition, tolerances, limits, threads);
// labels and the set name are not part of it.
std::string RunKey(const Cell& cell);

struct Suite {
  std::string path;
  std::string name;
  std::string description;
  std::string text;         // The file as read.
  std::string hash;         // FNV-1a of the text, 16 hex digits.
  std::vector<Cell> cells;  // In matrix order; skipped cells included.
  int excluded = 0;         // Cells left out by `exclude`.
};

// Reads, checks and expands a suite. Problems are instantiated (with their
// parameters) to check them, to find their default grid and to decide
// capabilities. `set_dirs` are searched for problem sets by name, in order.
Suite LoadSuite(const std::string& path, const Registry& registry,
                const std::vector<std::string>& set_dirs);

// LoadSuite in a child process (host/isolate.h): the same suite, and no
// plugin code runs in this process. A child that crashes, hangs or exits is a
// PluginError naming the suite and what the child was doing.
Suite LoadSuiteIsolated(const std::string& path, const Registry& registry,
                        const std::vector<std::string>& set_dirs);

// Where problem sets are searched: TRAJBENCH_SET_PATH (colon-separated), the
// source tree's problems/sets, <exe>/../share/trajbench/sets.
std::vector<std::string> DefaultSetDirs();

// A filter: comma-separated terms FIELD=GLOB or FIELD!=GLOB, all of which
// must hold. Fields: key, problem, set, problem_label, transcription,
// transcription_label, solver, solver_label, initializer, intervals, seed,
// repetition, method. Throws UsageError for an unknown field.
class CellFilter {
 public:
  explicit CellFilter(const std::string& expression);
  bool Matches(const Cell& cell) const;

 private:
  struct Term {
    std::string field, pattern;
    bool negate = false;
  };
  std::vector<Term> terms_;
};

// The value of a filterable field of a cell (see CellFilter), or nullopt.
std::optional<std::string> CellField(const Cell& cell,
                                     const std::string& field);

// Shard k of n (1-based): the cells whose position in key order, modulo n,
// is k - 1. Deterministic, balanced to one cell, independent of --jobs.
std::vector<Cell> Shard(const std::vector<Cell>& cells, int k, int n);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_SUITE_H_
