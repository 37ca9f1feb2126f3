// The cell: one run of a suite's matrix, its stable key, its JSON form, and
// the selections of cells (--filter, --shard, a suite's `exclude`).
#ifndef TRAJBENCH_HOST_CELL_H_
#define TRAJBENCH_HOST_CELL_H_

#include <cmath>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "host/loader.h"
#include "host/run.h"

namespace trajbench::host {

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
  // The suite's `refine` (RunSpec::refine); none when empty.
  std::optional<RefineSettings> refine;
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

// The cell's fields of its run record (FieldOrigin::kSpec and kCell): the
// runner's, whatever its worker said.
void SetCellFields(const Cell& cell, RunRecord* record);

// The stable key of a cell: 16 hex digits of a 64-bit FNV-1a hash of the
// canonical JSON of every parameter that can change the result or its
// verdict (plugins with their versions and builds, the host's build,
// options sorted by key, N, seed, repetition, tolerances, limits, threads);
// labels and the set name are not part of it.
std::string RunKey(const Cell& cell);

// A filter: comma-separated terms FIELD=GLOB or FIELD!=GLOB, all of which
// must hold. Over cells (`run --filter`) the fields are key, problem, set,
// problem_label, transcription, transcription_label, solver, solver_label,
// initializer, intervals, seed, repetition and method; over run records
// (`report --filter`) also every other scalar field of the record
// (`trajbench schema`; flags as 0 and 1, null as the empty string), key and
// set standing for run_key and problem_set. Throws UsageError for a
// malformed term or an unknown field, naming it.
class CellFilter {
 public:
  enum class Over { kCells, kRecords };
  explicit CellFilter(const std::string& expression, Over over = Over::kCells);
  bool Matches(const Cell& cell) const;
  // Precondition: constructed Over::kRecords.
  bool Matches(const RunRecord& record) const;
  bool empty() const { return terms_.empty(); }

 private:
  struct Term {
    std::string field, pattern;
    bool negate = false;
  };
  std::vector<Term> terms_;
};

// The value of a filterable field of a run record (see CellFilter), or
// nullopt.
std::optional<std::string> RecordField(const RunRecord& record,
                                       const std::string& field);

// The value of a filterable field of a cell (see CellFilter), or nullopt.
std::optional<std::string> CellField(const Cell& cell,
                                     const std::string& field);

// Shard k of n (1-based): the cells whose position in key order, modulo n,
// is k - 1. Deterministic, balanced to one cell, independent of --jobs.
std::vector<Cell> Shard(const std::vector<Cell>& cells, int k, int n);

// The options sorted by key, as "KEY=VALUE;" each: equal for the same
// options in any order (part of RunKey; identifies a problem's parameters).
std::string Canonical(OptionList options);

// Whether `value` matches the shell glob `pattern` (fnmatch(3), no flags):
// CellFilter's terms and a suite's `exclude` entries.
bool Glob(const std::string& pattern, const std::string& value);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_CELL_H_
