#include "host/suite.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <fnmatch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "host/isolate.h"
#include "host/provenance.h"
#include "trajbench/numbers.h"
#include "trajbench/transcription.h"

namespace trajbench::host {
namespace {

namespace fs = std::filesystem;

// Reads one YAML file with every error located: "FILE:LINE:COL: key 'K': ".
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void Fail(const YAML::Mark& mark, const std::string& key,
                         const std::string& message) const {
    std::string where = file_;
    if (!mark.is_null()) {
      where += fmt::format(":{}:{}", mark.line + 1, mark.column + 1);
    }
    throw SuiteError(fmt::format(
        "{}: {}{}", where, key.empty() ? "" : fmt::format("key '{}': ", key),
        message));
  }

  YAML::Node Load() const {
    std::ifstream in(file_);
    if (!in) Fail(YAML::Mark::null_mark(), "", "cannot read the file");
    try {
      return YAML::Load(in);
    } catch (const YAML::ParserException& e) {
      Fail(e.mark, "", "bad YAML: " + e.msg);
    }
  }

  // The map's entries, with an error for any key not in `allowed`.
  void CheckKeys(const YAML::Node& map, const std::string& context,
                 std::initializer_list<const char*> allowed) const {
    if (!map.IsMap()) Fail(map.Mark(), context, "expected a map");
    for (const auto& kv : map) {
      const std::string k = kv.first.as<std::string>();
      bool ok = false;
      for (const char* a : allowed) ok = ok || k == a;
      if (!ok) {
        std::string known;
        for (const char* a : allowed) {
          if (!known.empty()) known += ", ";
          known += a;
        }
        Fail(kv.first.Mark(), k,
             fmt::format("unknown key{} (known: {})",
                         context.empty() ? "" : " in " + context, known));
      }
    }
  }

  std::string Scalar(const YAML::Node& n, const std::string& key) const {
    if (!n.IsScalar()) Fail(n.Mark(), key, "expected a single value");
    return n.Scalar();
  }
  std::string String(const YAML::Node& n, const std::string& key) const {
    std::string s = Scalar(n, key);
    if (s.empty()) Fail(n.Mark(), key, "expected a non-empty string");
    return s;
  }
  // A label names rows in every table, plot and comparison: valid UTF-8
  // without control characters (a newline would break a table, a stray
  // byte the JSON of every run).
  std::string Label(const YAML::Node& n) const {
    const std::string s = String(n, "label");
    for (size_t i = 0; i < s.size();) {
      const unsigned char c = s[i];
      const int extra = c < 0x80           ? 0
                        : (c >> 5) == 0x6  ? 1
                        : (c >> 4) == 0xE  ? 2
                        : (c >> 3) == 0x1E ? 3
                                           : -1;
      bool ok = extra >= 0 && i + extra < s.size();
      for (int k = 1; ok && k <= extra; ++k) {
        ok = (static_cast<unsigned char>(s[i + k]) >> 6) == 0x2;
      }
      if (!ok) {
        Fail(n.Mark(), "label",
             fmt::format("not valid UTF-8 (byte {} of '{}')", i + 1, s));
      }
      if (c < 0x20 || c == 0x7F) {
        Fail(n.Mark(), "label",
             fmt::format("control character 0x{:02x} at byte {}", c, i + 1));
      }
      i += extra + 1;
    }
    return s;
  }
  double Double(const YAML::Node& n, const std::string& key) const {
    std::string s = Scalar(n, key);
    const std::optional<double> v = ParseReal(s);
    // Every real a suite holds (limits, tolerances, knots) must be finite:
    // an infinite limit or a NaN tolerance would fail every cell later.
    if (!v || !std::isfinite(*v)) {
      Fail(n.Mark(), key, fmt::format("expected a finite number, got '{}'", s));
    }
    return *v;
  }
  bool Bool(const YAML::Node& n, const std::string& key) const {
    std::string s = Scalar(n, key);
    if (s == "true") return true;
    if (s == "false") return false;
    Fail(n.Mark(), key, fmt::format("expected true or false, got '{}'", s));
  }
  int Int(const YAML::Node& n, const std::string& key, int min) const {
    std::string s = Scalar(n, key);
    // Out of range for an int: refused, never wrapped.
    const std::optional<int> v = ParseInt(s);
    const size_t sign = !s.empty() && (s[0] == '-' || s[0] == '+') ? 1 : 0;
    const bool digits =
        s.size() > sign && s.find_first_not_of("0123456789", sign) == s.npos;
    if (!v && digits) {
      Fail(n.Mark(), key,
           fmt::format("'{}' is out of range (at most {})", s,
                       std::numeric_limits<int>::max()));
    }
    if (!v) {
      Fail(n.Mark(), key, fmt::format("expected an integer, got '{}'", s));
    }
    if (*v < min) Fail(n.Mark(), key, fmt::format("must be at least {}", min));
    return *v;
  }
  // A value or a list of values.
  std::vector<int> IntList(const YAML::Node& n, const std::string& key,
                           int min) const {
    std::vector<int> out;
    if (n.IsSequence()) {
      for (const auto& e : n) out.push_back(Int(e, key, min));
      if (out.empty()) Fail(n.Mark(), key, "empty list (empty matrix)");
    } else {
      out.push_back(Int(n, key, min));
    }
    return out;
  }
  OptionList Options(const YAML::Node& n, const std::string& key) const {
    if (!n.IsMap()) Fail(n.Mark(), key, "expected a map of option: value");
    OptionList out;
    for (const auto& kv : n) {
      out.emplace_back(kv.first.as<std::string>(),
                       Scalar(kv.second, kv.first.as<std::string>()));
    }
    return out;
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

std::string Canonical(OptionList options) {
  std::sort(options.begin(), options.end());
  std::string s;
  for (const auto& [k, v] : options) s += k + "=" + v + ";";
  return s;
}

std::string DefaultLabel(const std::string& name, const OptionList& options) {
  if (options.empty()) return name;
  std::string s = name + "[";
  for (size_t i = 0; i < options.size(); ++i) {
    {
      if (i) s += ",";
      s += options[i].first + "=" + options[i].second;
    }
  }
  return s + "]";
}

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

// Checks a plugin's options as RunOne will, so that a bad option is a suite
// error (with its line) rather than a failed run.
void CheckOptions(const Reader& r, const YAML::Node& at, const std::string& key,
                  const PluginRecord& rec, const OptionList& options) {
  try {
    Breadcrumb(fmt::format("the option check of {} '{}'",
                           PluginKindName(rec.kind), rec.name));
    Registry::ResolveOptions(rec, options);
  } catch (const UsageError& e) {
    r.Fail(at.Mark(), key, e.what());
  }
}

struct ProblemEntry {
  std::string set;
  PluginChoice choice;
  std::vector<int> intervals;  // Empty: the grid decides.
  bool inline_intervals = false;
};

bool Glob(const std::string& pattern, const std::string& value) {
  return fnmatch(pattern.c_str(), value.c_str(), 0) == 0;
}

}  // namespace

std::string Cell::Method() const {
  return transcription.label + "/" + solver.label + "/" + initializer.label;
}

RunSpec Cell::ToRunSpec() const {
  RunSpec spec;
  spec.problem = problem.name;
  spec.transcription = transcription.name;
  spec.solver = solver.name;
  spec.initializer = initializer.name;
  spec.intervals = intervals;
  spec.knots = knots;
  for (const PluginChoice* c :
       {&problem, &transcription, &solver, &initializer}) {
    for (const auto& [k, v] : c->options) {
      spec.options.push_back(c->name + "." + k + "=" + v);
    }
  }
  spec.settings = settings;
  spec.metric_options.feasibility_tolerance = metric_feasibility_tolerance;
  spec.metric_options.continuity_tolerance = continuity_tolerance;
  spec.metric_options.resimulation_tolerance = resimulation_tolerance;
  spec.gap_tolerance = gap_tolerance;
  spec.init_fallback = init_fallback;
  return spec;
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
          {"build", build}};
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
  // What judges the run (the verdict is part of its result).
  s += fmt::format("|threads={}|cont={}|resim={}|gap={}|build={}", c.threads,
                   c.continuity_tolerance, c.resimulation_tolerance,
                   c.gap_tolerance, c.build);
  return Fnv1aHex(s);
}

std::vector<std::string> DefaultSetDirs() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("TRAJBENCH_SET_PATH")) {
    std::stringstream ss(env);
    std::string d;
    while (std::getline(ss, d, ':')) {
      if (!d.empty()) dirs.push_back(d);
    }
  }
#ifdef TRAJBENCH_SOURCE_DIR
  dirs.push_back(std::string(TRAJBENCH_SOURCE_DIR) + "/problems/sets");
#endif
  dirs.push_back(ExecutableDirectory() + "/../share/trajbench/sets");
  return dirs;
}

namespace {

// Reads a problem set file: name, description, problems: [{problem,
// intervals, params}].
std::vector<ProblemEntry> ReadSet(const std::string& file,
                                  const std::string& set_name) {
  Reader r(file);
  YAML::Node root = r.Load();
  if (!root.IsMap()) r.Fail(root.Mark(), "", "a problem set is a map");
  r.CheckKeys(root, "a problem set", {"name", "description", "problems"});
  YAML::Node list = root["problems"];
  if (!list) r.Fail(root.Mark(), "problems", "missing");
  if (!list.IsSequence() || list.size() == 0) {
    r.Fail(list.Mark(), "problems", "expected a non-empty list");
  }
  std::vector<ProblemEntry> out;
  for (const auto& e : list) {
    r.CheckKeys(e, "a set's problem",
                {"problem", "intervals", "params", "label", "description"});
    if (!e["problem"]) r.Fail(e.Mark(), "problem", "missing");
    ProblemEntry p;
    p.set = set_name;
    p.choice.name = r.String(e["problem"], "problem");
    if (e["params"]) p.choice.options = r.Options(e["params"], "params");
    p.choice.label = e["label"] ? r.Label(e["label"])
                                : DefaultLabel(p.choice.name, p.choice.options);
    if (e["intervals"]) p.intervals = r.IntList(e["intervals"], "intervals", 1);
    out.push_back(std::move(p));
  }
  return out;
}

// Two variants (another plugin or other options) under one label would be
// one row in every table and one name in every comparison: refused, at the
// second, naming the first's line.
void CheckLabel(const Reader& r, const std::string& key,
                const PluginChoice& first, const YAML::Mark& first_at,
                const PluginChoice& second, const YAML::Mark& second_at) {
  if (first.label != second.label) return;
  auto sorted = [](OptionList o) {
    std::sort(o.begin(), o.end());
    return o;
  };
  if (first.name == second.name &&
      sorted(first.options) == sorted(second.options)) {
    return;
  }
  r.Fail(second_at, key,
         fmt::format("label '{}' is already used at line {} for another "
                     "variant ({}); give each variant a label of its own",
                     second.label, first_at.line + 1, first.name));
}

std::vector<PluginChoice> ReadChoices(const Reader& r, const YAML::Node& root,
                                      const char* key, PluginKind kind,
                                      const Registry& registry, bool required,
                                      std::vector<YAML::Mark>* marks) {
  std::vector<PluginChoice> out;
  std::vector<YAML::Mark> own_marks;  // One per entry of out.
  YAML::Node n = root[key];
  if (!n) {
    if (required) r.Fail(root.Mark(), key, "missing");
    return out;
  }
  auto add = [&](const PluginChoice& c, const YAML::Node& at) {
    const PluginRecord* rec = registry.Find(kind, c.name);
    if (rec == nullptr) {
      std::string known;
      for (const auto& p : registry.plugins()) {
        if (p.kind != kind) continue;
        if (!known.empty()) known += ", ";
        known += p.name;
      }
      r.Fail(at.Mark(), key,
             fmt::format("unknown {} '{}' (known: {})", PluginKindName(kind),
                         c.name, known));
    }
    CheckOptions(r, at, key, *rec, c.options);
    for (size_t i = 0; i < out.size(); ++i) {
      CheckLabel(r, key, out[i], own_marks[i], c, at.Mark());
    }
    out.push_back(c);
    own_marks.push_back(at.Mark());
    marks->push_back(at.Mark());
  };
  if (n.IsScalar() && n.Scalar() == "all") {
    for (const auto& p : registry.plugins()) {
      if (p.kind == kind) add({p.name, p.name, {}}, n);
    }
  } else if (n.IsSequence()) {
    for (const auto& e : n) {
      if (e.IsScalar()) {
        std::string name = r.String(e, key);
        add({name, name, {}}, e);
      } else {
        r.CheckKeys(e, key, {"name", "label", "options"});
        if (!e["name"]) r.Fail(e.Mark(), "name", "missing");
        PluginChoice c;
        c.name = r.String(e["name"], "name");
        if (e["options"]) c.options = r.Options(e["options"], "options");
        c.label =
            e["label"] ? r.Label(e["label"]) : DefaultLabel(c.name, c.options);
        add(c, e);
      }
    }
  } else {
    r.Fail(n.Mark(), key, "expected a list (or the word 'all')");
  }
  if (out.empty()) r.Fail(n.Mark(), key, "empty list (empty matrix)");
  return out;
}

}  // namespace

Suite LoadSuite(const std::string& path, const Registry& registry,
                const std::vector<std::string>& set_dirs) {
  Reader r(path);
  Suite suite;
  suite.path = path;
  {
    std::ifstream in(path);
    std::stringstream ss;
    ss << in.rdbuf();
    suite.text = ss.str();
  }
  YAML::Node root = r.Load();
  if (!root.IsMap()) r.Fail(root.Mark(), "", "a suite is a map of keys");
  r.CheckKeys(root, "",
              {"name", "description", "problems", "transcriptions", "solvers",
               "initializers", "grids", "seeds", "repetitions", "exclude",
               "initializer_fallback", "limits", "tolerances"});
  suite.hash = Fnv1aHex(suite.text);
  suite.name = root["name"] ? r.String(root["name"], "name")
                            : fs::path(path).stem().string();
  if (root["description"]) {
    suite.description = r.Scalar(root["description"], "description");
  }

  // Problems, with sets expanded.
  std::vector<ProblemEntry> problems;
  std::vector<YAML::Mark> problem_marks;
  YAML::Node plist = root["problems"];
  if (!plist) r.Fail(root.Mark(), "problems", "missing");
  if (!plist.IsSequence()) r.Fail(plist.Mark(), "problems", "expected a list");
  for (const auto& e : plist) {
    if (e.IsScalar()) {
      problems.push_back({"", {e.Scalar(), e.Scalar(), {}}, {}, false});
      problem_marks.push_back(e.Mark());
      continue;
    }
    r.CheckKeys(e, "problems",
                {"set", "problem", "label", "params", "intervals"});
    if (e["set"]) {
      if (e["problem"] || e["params"] || e["label"]) {
        r.Fail(e.Mark(), "set", "an entry is a set or a problem, not both");
      }
      std::string name = r.String(e["set"], "set");
      std::string file;
      if (name.ends_with(".yaml") || name.ends_with(".yml")) {
        file = (fs::path(path).parent_path() / name).string();
      } else {
        for (const auto& d : set_dirs) {
          if (fs::exists(fs::path(d) / (name + ".yaml"))) {
            file = (fs::path(d) / (name + ".yaml")).string();
            break;
          }
        }
      }
      if (file.empty() || !fs::exists(file)) {
        std::string searched;
        for (const auto& d : set_dirs) searched += " " + d;
        r.Fail(e["set"].Mark(), "set",
               fmt::format("unknown problem set '{}' (searched:{})", name,
                           searched));
      }
      std::vector<int> override;
      if (e["intervals"]) override = r.IntList(e["intervals"], "intervals", 1);
      for (ProblemEntry p : ReadSet(file, fs::path(name).stem().string())) {
        if (!override.empty()) {
          p.intervals = override;
          p.inline_intervals = true;
        }
        problems.push_back(std::move(p));
        problem_marks.push_back(e.Mark());
      }
      continue;
    }
    if (!e["problem"]) r.Fail(e.Mark(), "problem", "missing (or give a set)");
    ProblemEntry p;
    p.choice.name = r.String(e["problem"], "problem");
    if (e["params"]) p.choice.options = r.Options(e["params"], "params");
    p.choice.label = e["label"] ? r.Label(e["label"])
                                : DefaultLabel(p.choice.name, p.choice.options);
    if (e["intervals"]) {
      p.intervals = r.IntList(e["intervals"], "intervals", 1);
      p.inline_intervals = true;
    }
    problems.push_back(std::move(p));
    problem_marks.push_back(e.Mark());
  }
  if (problems.empty()) {
    r.Fail(plist.Mark(), "problems", "empty list (empty matrix)");
  }
  for (size_t j = 1; j < problems.size(); ++j) {
    for (size_t i = 0; i < j; ++i) {
      CheckLabel(r, "problems", problems[i].choice, problem_marks[i],
                 problems[j].choice, problem_marks[j]);
    }
  }

  std::vector<YAML::Mark> marks;
  auto transcriptions =
      ReadChoices(r, root, "transcriptions", PluginKind::kTranscription,
                  registry, true, &marks);
  auto solvers = ReadChoices(r, root, "solvers", PluginKind::kSolver, registry,
                             true, &marks);
  auto initializers =
      ReadChoices(r, root, "initializers", PluginKind::kInitializer, registry,
                  false, &marks);
  if (initializers.empty()) {
    const PluginRecord* lin = registry.Find(PluginKind::kInitializer, "linear");
    if (lin == nullptr) {
      r.Fail(root.Mark(), "initializers",
             "not given, and the default initializer 'linear' is not loaded");
    }
    initializers.push_back({"linear", "linear", {}});
  }

  // grids: a list whose entries are N (a uniform grid) or explicit
  // normalized knots [0, ..., 1].
  std::vector<int> grids;
  std::vector<std::vector<double>> knot_grids;
  if (root["grids"]) {
    const YAML::Node& g = root["grids"];
    if (g.IsSequence()) {
      for (const auto& e : g) {
        if (e.IsSequence()) {
          Grid grid;
          for (const auto& k : e) grid.tau.push_back(r.Double(k, "grids"));
          std::string bad = grid.Validate();
          if (!bad.empty()) r.Fail(e.Mark(), "grids", "knots: " + bad);
          knot_grids.push_back(grid.tau);
          grids.push_back(grid.intervals());
        } else {
          grids.push_back(r.Int(e, "grids", 1));
          knot_grids.emplace_back();
        }
      }
      if (grids.empty()) r.Fail(g.Mark(), "grids", "empty list (empty matrix)");
    } else {
      grids.push_back(r.Int(g, "grids", 1));
      knot_grids.emplace_back();
    }
  }
  std::vector<int> seeds = {0};
  if (root["seeds"]) seeds = r.IntList(root["seeds"], "seeds", 0);
  int repetitions = 1;
  if (root["repetitions"]) {
    repetitions = r.Int(root["repetitions"], "repetitions", 1);
  }

  Cell proto;
  if (root["initializer_fallback"]) {
    proto.init_fallback =
        r.Bool(root["initializer_fallback"], "initializer_fallback");
  }
  // A real of a map, at least (or above, when `strict`) `min`: a negative
  // tolerance or grace would be taken silently and fail every cell later.
  auto real = [&r](const YAML::Node& map, const char* key, double* into,
                   double min, bool strict) {
    if (!map[key]) return;
    *into = r.Double(map[key], key);
    if (strict ? !(*into > min) : !(*into >= min)) {
      r.Fail(map[key].Mark(), key,
             min == 0 && strict ? "must be positive"
                                : fmt::format("must be at least {}", min));
    }
  };
  if (YAML::Node l = root["limits"]) {
    r.CheckKeys(l, "limits", {"time", "memory_mb", "grace", "threads"});
    real(l, "time", &proto.time_limit, 0, true);
    real(l, "memory_mb", &proto.memory_limit_mb, 0, false);  // 0: none.
    real(l, "grace", &proto.grace, 0, false);
    if (l["threads"]) proto.threads = r.Int(l["threads"], "threads", 1);
  }
  if (YAML::Node t = root["tolerances"]) {
    r.CheckKeys(
        t, "tolerances",
        {"optimality", "feasibility", "max_iterations", "metric_feasibility",
         "continuity", "resimulation", "gap", "objective", "solver_time"});
    real(t, "optimality", &proto.settings.optimality_tolerance, 0, true);
    real(t, "feasibility", &proto.settings.feasibility_tolerance, 0, true);
    if (t["max_iterations"]) {
      proto.settings.max_iterations =
          r.Int(t["max_iterations"], "max_iterations", 1);
    }
    real(t, "solver_time", &proto.settings.max_wall_time, 0,
         false);  // 0: none.
    real(t, "metric_feasibility", &proto.metric_feasibility_tolerance, 0, true);
    real(t, "objective", &proto.objective_tolerance, 0, true);
    real(t, "continuity", &proto.continuity_tolerance, 0, true);
    real(t, "resimulation", &proto.resimulation_tolerance, 0, true);
    real(t, "gap", &proto.gap_tolerance, 0, true);
  }

  // Exclusions: every field of an entry must match (globs).
  std::vector<std::vector<std::pair<std::string, std::string>>> excludes;
  if (YAML::Node ex = root["exclude"]) {
    if (!ex.IsSequence())
      r.Fail(ex.Mark(), "exclude", "expected a list of maps");
    Cell probe;
    for (const auto& e : ex) {
      if (!e.IsMap() || e.size() == 0) {
        r.Fail(e.Mark(), "exclude",
               "expected a non-empty map of field: pattern");
      }
      std::vector<std::pair<std::string, std::string>> terms;
      for (const auto& kv : e) {
        std::string field = kv.first.as<std::string>();
        if (!CellField(probe, field)) {
          r.Fail(kv.first.Mark(), field, "unknown field in exclude");
        }
        terms.emplace_back(field, r.Scalar(kv.second, field));
      }
      excludes.push_back(std::move(terms));
    }
  }

  // Problems are instantiated once per (name, params): to check them, to
  // read their default grid and to decide capabilities.
  struct ProblemFacts {
    int default_intervals;
    ProblemInfo info;
  };
  std::map<std::string, ProblemFacts> facts;
  for (size_t i = 0; i < problems.size(); ++i) {
    const ProblemEntry& p = problems[i];
    std::string id = p.choice.name + "|" + Canonical(p.choice.options);
    if (facts.count(id)) continue;
    const PluginRecord* rec =
        registry.Find(PluginKind::kProblem, p.choice.name);
    if (rec == nullptr) {
      std::string known;
      for (const auto& q : registry.plugins()) {
        if (q.kind == PluginKind::kProblem) {
          if (!known.empty()) known += ", ";
          known += q.name;
        }
      }
      r.Fail(
          problem_marks[i], "problem",
          fmt::format("unknown problem '{}'{} (known: {})", p.choice.name,
                      p.set.empty() ? "" : " in set '" + p.set + "'", known));
    }
    try {
      const std::string params = Canonical(p.choice.options);
      Breadcrumb(fmt::format("problem '{}'{}", p.choice.name,
                             params.empty() ? "" : " with params " + params));
      auto problem = Registry::Create<Problem>(*rec, p.choice.options);
      facts[id] = {problem->info().default_intervals, problem->info()};
    } catch (const std::exception& e) {
      r.Fail(problem_marks[i], "params", e.what());
    }
  }

  for (const ProblemEntry& p : problems) {
    const ProblemFacts& f =
        facts.at(p.choice.name + "|" + Canonical(p.choice.options));
    std::vector<int> ns = p.inline_intervals ? p.intervals
                          : !grids.empty()   ? grids
                          : !p.intervals.empty()
                              ? p.intervals
                              : std::vector<int>{f.default_intervals};
    // The explicit knots of each entry of ns (empty: uniform).
    std::vector<std::vector<double>> ks(ns.size());
    if (!p.inline_intervals && !grids.empty()) ks = knot_grids;
    for (const PluginChoice& t : transcriptions) {
      for (const PluginChoice& s : solvers) {
        std::string gap = CapabilityGap(
            f.info, *registry.Find(PluginKind::kTranscription, t.name),
            *registry.Find(PluginKind::kSolver, s.name));
        for (const PluginChoice& in : initializers) {
          for (size_t gi = 0; gi < ns.size(); ++gi) {
            const int n = ns[gi];
            for (int seed : seeds) {
              for (int rep = 0; rep < repetitions; ++rep) {
                Cell c = proto;
                c.problem_set = p.set;
                c.problem = p.choice;
                c.transcription = t;
                c.solver = s;
                c.initializer = in;
                c.intervals = n;
                c.knots = ks[gi];
                c.seed = seed;
                c.repetition = rep;
                c.skip_reason = gap;
                // A plugin that declares a `seed` option gets the cell's seed
                // unless the suite sets it.
                for (PluginChoice* pc : {&c.problem, &c.transcription,
                                         &c.solver, &c.initializer}) {
                  PluginKind kind =
                      pc == &c.problem         ? PluginKind::kProblem
                      : pc == &c.transcription ? PluginKind::kTranscription
                      : pc == &c.solver        ? PluginKind::kSolver
                                               : PluginKind::kInitializer;
                  const PluginRecord* rec = registry.Find(kind, pc->name);
                  c.build += fmt::format("{}@{}#{};", rec->name, rec->version,
                                         rec->build_id);
                  bool declares = false, given = false;
                  for (const auto& o : rec->options)
                    declares |= o.name == "seed";
                  for (const auto& o : pc->options) given |= o.first == "seed";
                  if (declares && !given) {
                    pc->options.emplace_back("seed", std::to_string(seed));
                  }
                }
                c.build += "host#" + HostBuildId();
                c.key = RunKey(c);
                bool excluded = false;
                for (const auto& terms : excludes) {
                  bool all = true;
                  for (const auto& [field, pattern] : terms) {
                    all = all && Glob(pattern, *CellField(c, field));
                  }
                  excluded = excluded || all;
                }
                if (excluded) {
                  ++suite.excluded;
                  continue;
                }
                suite.cells.push_back(std::move(c));
              }
            }
          }
        }
      }
    }
  }
  if (suite.cells.empty()) {
    r.Fail(root["exclude"] ? root["exclude"].Mark() : root.Mark(), "exclude",
           "every cell is excluded (empty matrix)");
  }
  std::set<std::string> seen;
  for (const Cell& c : suite.cells) {
    if (!seen.insert(c.key).second) {
      r.Fail(root.Mark(), "problems",
             fmt::format("two cells have the same parameters (run key {}: {} "
                         "N={} {}); list each variant once",
                         c.key, c.problem.label, c.intervals, c.Method()));
    }
  }
  return suite;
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

CellFilter::CellFilter(const std::string& expression) {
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
    if (!CellField(probe, t.field)) {
      throw UsageError("--filter: unknown field '" + t.field +
                       "' (known: key, problem, problem_label, set, "
                       "transcription, transcription_label, solver, "
                       "solver_label, initializer, intervals, seed, "
                       "repetition, method)");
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

Suite LoadSuiteIsolated(const std::string& path, const Registry& registry,
                        const std::vector<std::string>& set_dirs) {
  nlohmann::json j;
  try {
    j = RunIsolated(
        [&] {
          Suite s = LoadSuite(path, registry, set_dirs);
          nlohmann::json cells = nlohmann::json::array();
          for (const Cell& c : s.cells) cells.push_back(c.ToJson());
          return nlohmann::json{{"path", s.path},
                                {"name", s.name},
                                {"description", s.description},
                                {"text", s.text},
                                {"hash", s.hash},
                                {"excluded", s.excluded},
                                {"cells", cells}};
        },
        IsolationTimeout());
  } catch (const IsolationError& e) {
    throw PluginError(fmt::format(
        "{}: reading the suite runs plugin code (problem constructors, "
        "option checks) in a child process, which {}",
        path, e.what()));
  }
  Suite s;
  s.path = j.at("path").get<std::string>();
  s.name = j.at("name").get<std::string>();
  s.description = j.at("description").get<std::string>();
  s.text = j.at("text").get<std::string>();
  s.hash = j.at("hash").get<std::string>();
  s.excluded = j.at("excluded").get<int>();
  for (const auto& c : j.at("cells")) s.cells.push_back(Cell::FromJson(c));
  return s;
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
