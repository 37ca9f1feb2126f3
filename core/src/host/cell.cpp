// The cell: its method, its RunSpec, its JSON form and back, its stable key,
// and the selections of cells (CellFilter, Shard).
#include "host/cell.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fnmatch.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

namespace trajbench::host {
namespace {

nlohmann::json OptionsJson(const OptionList& options) {
  nlohmann::json j = nlohmann::json::array();
  for (const auto& [k, v] : options) j.push_back({k, v});
  return j;
}

OptionList OptionsFromJson(const nlohmann::json& j) {
  OptionList out;
  for (const auto& e : j) {
    out.emplace_back(e.at(0).get<std::string>(), e.at(1).get<std::string>());
  }
  return out;
}

nlohmann::json ChoiceJson(const PluginChoice& c) {
  return {{"name", c.name},
          {"label", c.label},
          {"options", OptionsJson(c.options)}};
}

PluginChoice ChoiceFromJson(const nlohmann::json& j) {
  return {j.at("name").get<std::string>(), j.at("label").get<std::string>(),
          OptionsFromJson(j.at("options"))};
}

}  // namespace

std::string Canonical(OptionList options) {
  std::sort(options.begin(), options.end());
  std::string s;
  for (const auto& [k, v] : options) s += k + "=" + v + ";";
  return s;
}

bool Glob(const std::string& pattern, const std::string& value) {
  return fnmatch(pattern.c_str(), value.c_str(), 0) == 0;
}

std::string Cell::Method() const {
  return transcription.label + "/" + solver.label + "/" + initializer.label;
}

RunSpec Cell::ToRunSpec() const {
  RunSpec spec;
  spec.problem = problem;
  spec.transcription = transcription;
  spec.solver = solver;
  spec.initializer = initializer;
  spec.intervals = intervals;
  spec.knots = knots;
  spec.settings = settings;
  spec.metric_options.feasibility_tolerance = metric_feasibility_tolerance;
  spec.metric_options.continuity_tolerance = continuity_tolerance;
  spec.metric_options.resimulation_tolerance = resimulation_tolerance;
  spec.gap_tolerance = gap_tolerance;
  spec.init_fallback = init_fallback;
  spec.refine = refine;
  return spec;
}

void SetCellFields(const Cell& cell, RunRecord* record) {
  SetSpecFields(cell.ToRunSpec(), record);
  RunRecord& r = *record;
  r.Set(Field::run_key, cell.key);
  r.Set(Field::problem_label, cell.problem.label);
  r.Set(Field::problem_set, cell.problem_set);
  r.Set(Field::transcription_label, cell.transcription.label);
  r.Set(Field::solver_label, cell.solver.label);
  r.Set(Field::initializer_label, cell.initializer.label);
  r.Set(Field::method, cell.Method());
  r.Set(Field::seed, cell.seed);
  r.Set(Field::repetition, cell.repetition);
  r.Set(Field::time_limit, cell.time_limit);
  r.Set(Field::memory_limit_mb, cell.memory_limit_mb);
  r.Set(Field::objective_tolerance, cell.objective_tolerance);
  r.Set(Field::threads, cell.threads);
  r.Set(Field::build, cell.build);
}

nlohmann::json Cell::ToJson() const {
  return {{"key", key},
          {"problem_set", problem_set},
          {"problem", ChoiceJson(problem)},
          {"transcription", ChoiceJson(transcription)},
          {"solver", ChoiceJson(solver)},
          {"initializer", ChoiceJson(initializer)},
          {"intervals", intervals},
          {"knots", knots},
          {"seed", seed},
          {"repetition", repetition},
          {"init_fallback", init_fallback},
          {"optimality_tolerance", settings.optimality_tolerance},
          {"feasibility_tolerance", settings.feasibility_tolerance},
          {"max_iterations", settings.max_iterations},
          {"solver_time_limit", settings.max_wall_time},
          {"metric_feasibility_tolerance", metric_feasibility_tolerance},
          {"continuity_tolerance", continuity_tolerance},
          {"resimulation_tolerance", resimulation_tolerance},
          {"gap_tolerance", std::isnan(gap_tolerance)
                                ? nlohmann::json(nullptr)
                                : nlohmann::json(gap_tolerance)},
          {"time_limit", time_limit},
          {"grace", grace},
          {"memory_limit_mb", memory_limit_mb},
          {"threads", threads},
          {"objective_tolerance", objective_tolerance},
          {"skip_reason", skip_reason},
          {"build", build},
          {"refine", refine ? refine->ToJson() : nlohmann::json()}};
}

Cell Cell::FromJson(const nlohmann::json& j) {
  Cell c;
  c.key = j.at("key").get<std::string>();
  c.problem_set = j.at("problem_set").get<std::string>();
  c.problem = ChoiceFromJson(j.at("problem"));
  c.transcription = ChoiceFromJson(j.at("transcription"));
  c.solver = ChoiceFromJson(j.at("solver"));
  c.initializer = ChoiceFromJson(j.at("initializer"));
  c.intervals = j.at("intervals").get<int>();
  if (j.contains("knots")) c.knots = j.at("knots").get<std::vector<double>>();
  c.seed = j.at("seed").get<int>();
  c.repetition = j.at("repetition").get<int>();
  c.init_fallback = j.value("init_fallback", false);
  c.settings.optimality_tolerance = j.at("optimality_tolerance").get<double>();
  c.settings.feasibility_tolerance =
      j.at("feasibility_tolerance").get<double>();
  c.settings.max_iterations = j.at("max_iterations").get<int>();
  c.settings.max_wall_time = j.at("solver_time_limit").get<double>();
  c.metric_feasibility_tolerance =
      j.at("metric_feasibility_tolerance").get<double>();
  c.continuity_tolerance = j.at("continuity_tolerance").get<double>();
  c.resimulation_tolerance = j.at("resimulation_tolerance").get<double>();
  c.gap_tolerance = j.at("gap_tolerance").is_null()
                        ? NAN
                        : j.at("gap_tolerance").get<double>();
  c.time_limit = j.at("time_limit").get<double>();
  c.grace = j.at("grace").get<double>();
  c.memory_limit_mb = j.at("memory_limit_mb").get<double>();
  c.threads = j.value("threads", 1);
  c.objective_tolerance = j.at("objective_tolerance").get<double>();
  c.skip_reason = j.at("skip_reason").get<std::string>();
  c.build = j.value("build", "");
  if (j.contains("refine") && !j.at("refine").is_null()) {
    c.refine = RefineSettings::FromJson(j.at("refine"));
  }
  return c;
}

std::string RunKey(const Cell& c) {
  // fmt's {} for doubles is the shortest round-trip form: stable.
  std::string s = fmt::format(
      "v2|p={}|{}|t={}|{}|s={}|{}|i={}|{}|N={}|seed={}|rep={}|opt={}|feas={}|"
      "iter={}|stl={}|mfeas={}|tl={}|mem={}",
      c.problem.name, Canonical(c.problem.options), c.transcription.name,
      Canonical(c.transcription.options), c.solver.name,
      Canonical(c.solver.options), c.initializer.name,
      Canonical(c.initializer.options), c.intervals, c.seed, c.repetition,
      c.settings.optimality_tolerance, c.settings.feasibility_tolerance,
      c.settings.max_iterations, c.settings.max_wall_time,
      c.metric_feasibility_tolerance, c.time_limit, c.memory_limit_mb);
  // Uniform grids keep the keys they always had.
  if (!c.knots.empty()) s += fmt::format("|knots={}", fmt::join(c.knots, ","));
  if (c.init_fallback) s += "|fallback=1";
  if (c.refine) s += "|refine=" + c.refine->ToJson().dump();
  // What judges the run (the verdict is part of its result).
  s += fmt::format("|threads={}|cont={}|resim={}|gap={}|build={}", c.threads,
                   c.continuity_tolerance, c.resimulation_tolerance,
                   c.gap_tolerance, c.build);
  return Fnv1aHex(s);
}

std::optional<std::string> CellField(const Cell& c, const std::string& f) {
  if (f == "key") return c.key;
  if (f == "problem") return c.problem.name;
  if (f == "problem_label") return c.problem.label;
  if (f == "set") return c.problem_set;
  if (f == "transcription") return c.transcription.name;
  if (f == "transcription_label") return c.transcription.label;
  if (f == "solver") return c.solver.name;
  if (f == "solver_label") return c.solver.label;
  if (f == "initializer") return c.initializer.name;
  if (f == "intervals") return std::to_string(c.intervals);
  if (f == "seed") return std::to_string(c.seed);
  if (f == "repetition") return std::to_string(c.repetition);
  if (f == "method") return c.Method();
  return std::nullopt;
}

std::optional<std::string> RecordField(const RunRecord& r,
                                       const std::string& f) {
  const std::optional<Field> field = FindField(f == "key"   ? "run_key"
                                               : f == "set" ? "problem_set"
                                                            : f);
  if (!field || Spec(*field).type == FieldType::kJson) return std::nullopt;
  const nlohmann::json& v = r[*field];
  if (v.is_null()) return std::string();
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return std::string(v.get<bool>() ? "1" : "0");
  return v.dump();
}

CellFilter::CellFilter(const std::string& expression, Over over) {
  std::stringstream ss(expression);
  std::string term;
  Cell probe;
  while (std::getline(ss, term, ',')) {
    if (term.empty()) continue;
    Term t;
    auto ne = term.find("!=");
    auto eq = term.find('=');
    if (ne != std::string::npos) {
      t.field = term.substr(0, ne);
      t.pattern = term.substr(ne + 2);
      t.negate = true;
    } else if (eq != std::string::npos) {
      t.field = term.substr(0, eq);
      t.pattern = term.substr(eq + 1);
    } else {
      throw UsageError("--filter: malformed term '" + term +
                       "': expected FIELD=GLOB or FIELD!=GLOB");
    }
    const bool known = over == Over::kCells
                           ? CellField(probe, t.field).has_value()
                           : RecordField(RunRecord(), t.field).has_value();
    if (!known) {
      throw UsageError(
          "--filter: unknown field '" + t.field +
          "' (known: key, problem, problem_label, set, transcription, "
          "transcription_label, solver, solver_label, initializer, "
          "intervals, seed, repetition, method" +
          (over == Over::kRecords ? ", and every scalar field of `trajbench "
                                    "schema`)"
                                  : ")"));
    }
    terms_.push_back(std::move(t));
  }
}

bool CellFilter::Matches(const Cell& c) const {
  for (const Term& t : terms_) {
    if (Glob(t.pattern, *CellField(c, t.field)) == t.negate) return false;
  }
  return true;
}

bool CellFilter::Matches(const RunRecord& r) const {
  for (const Term& t : terms_) {
    if (Glob(t.pattern, *RecordField(r, t.field)) == t.negate) return false;
  }
  return true;
}

std::vector<Cell> Shard(const std::vector<Cell>& cells, int k, int n) {
  std::vector<const Cell*> sorted;
  for (const Cell& c : cells) sorted.push_back(&c);
  std::sort(sorted.begin(), sorted.end(),
            [](const Cell* a, const Cell* b) { return a->key < b->key; });
  std::set<std::string> mine;
  for (size_t i = 0; i < sorted.size(); ++i) {
    if (static_cast<int>(i % n) == k - 1) mine.insert(sorted[i]->key);
  }
  std::vector<Cell> out;  // Matrix order, for readable progress.
  for (const Cell& c : cells) {
    if (mine.count(c.key)) out.push_back(c);
  }
  return out;
}

}  // namespace trajbench::host
