#include "host/record.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <map>
#include <stdexcept>

namespace trajbench::host {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

nlohmann::json WriteReal(const nlohmann::json& v) {
  return v.is_number_float() ? RealToJson(v.get<double>()) : v;
}

}  // namespace

nlohmann::json RealToJson(double value) {
  if (std::isnan(value)) return nullptr;
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  return value;
}

double RealFromJson(const nlohmann::json& value) {
  if (value.is_number()) return value.get<double>();
  if (value == "inf") return kInf;
  if (value == "-inf") return -kInf;
  return NAN;
}

std::string_view FieldTypeName(FieldType type) {
  switch (type) {
    case FieldType::kText:
      return "text";
    case FieldType::kInteger:
      return "integer";
    case FieldType::kBool:
      return "bool";
    case FieldType::kReal:
      return "real";
    case FieldType::kJson:
      return "JSON";
  }
  return "?";
}

const char* FieldSqlType(FieldType type) {
  switch (type) {
    // The declared types say what a column holds to readers of the
    // database (scripts/trajbench_results.py); their affinities are
    // SQLite's INTEGER and TEXT.
    case FieldType::kInteger:
      return "INTEGER";
    case FieldType::kBool:
      return "INTEGER BOOLEAN";
    case FieldType::kReal:
      return "REAL";
    case FieldType::kText:
      return "TEXT";
    case FieldType::kJson:
      return "TEXT JSON";
  }
  return "TEXT";
}

std::string_view FieldOriginName(FieldOrigin origin) {
  switch (origin) {
    case FieldOrigin::kSpec:
      return "spec";
    case FieldOrigin::kCell:
      return "cell";
    case FieldOrigin::kRun:
      return "run";
    case FieldOrigin::kProcess:
      return "process";
  }
  return "?";
}

const std::vector<FieldSpec>& RunFields() {
  static const std::vector<FieldSpec> fields = {
#define TRAJBENCH_FIELD_SPEC(name, type, origin, unit, meaning) \
  {Field::name, #name, FieldType::type, FieldOrigin::origin, unit, meaning},
      TRAJBENCH_RUN_FIELDS(TRAJBENCH_FIELD_SPEC)
#undef TRAJBENCH_FIELD_SPEC
  };
  return fields;
}

const FieldSpec& Spec(Field field) {
  return RunFields()[static_cast<int>(field)];
}

std::optional<Field> FindField(std::string_view name) {
  static const std::map<std::string, Field, std::less<>> by_name = [] {
    std::map<std::string, Field, std::less<>> m;
    for (const FieldSpec& f : RunFields()) m.emplace(f.name, f.field);
    return m;
  }();
  auto it = by_name.find(name);
  if (it == by_name.end()) return std::nullopt;
  return it->second;
}

std::string FieldTableMarkdown() {
  std::string s =
      "| field | type | unit | set by | meaning |\n|---|---|---|---|---|\n";
  for (const FieldSpec& f : RunFields()) {
    s += fmt::format("| {} | {} | {} | {} | {} |\n", f.name,
                     FieldTypeName(f.type), f.unit, FieldOriginName(f.origin),
                     f.meaning);
  }
  return s;
}

RunRecord::RunRecord() : values_(RunFields().size()) {}

double RunRecord::Real(Field field) const {
  const nlohmann::json& v = (*this)[field];
  if (v.is_boolean()) return v.get<bool>() ? 1 : 0;
  return v.is_number() ? v.get<double>() : NAN;
}

std::string RunRecord::Text(Field field) const {
  const nlohmann::json& v = (*this)[field];
  return v.is_string() ? v.get<std::string>() : std::string();
}

bool RunRecord::Flag(Field field) const {
  const nlohmann::json& v = (*this)[field];
  return v.is_boolean() && v.get<bool>();
}

void RunRecord::Set(Field field, nlohmann::json v) {
  const FieldSpec& spec = Spec(field);
  nlohmann::json& slot = values_[static_cast<int>(field)];
  auto refuse = [&] {
    throw std::invalid_argument(
        fmt::format("run record: field '{}' ({}) cannot hold {}", spec.name,
                    FieldTypeName(spec.type), v.dump().substr(0, 80)));
  };
  if (v.is_null() || (v.is_number_float() && std::isnan(v.get<double>()))) {
    slot = nullptr;
    return;
  }
  switch (spec.type) {
    case FieldType::kText:
      if (!v.is_string()) refuse();
      break;
    case FieldType::kInteger:
      if (v.is_boolean()) refuse();
      if (!v.is_number_integer()) {
        // An integral double (a JSON writer's 3.0) is still the integer.
        if (!v.is_number_float() ||
            v.get<double>() != std::trunc(v.get<double>()))
          refuse();
        v = static_cast<int64_t>(v.get<double>());
      }
      break;
    case FieldType::kBool:
      if (v.is_number_integer() && (v == 0 || v == 1)) v = v == 1;
      if (!v.is_boolean()) refuse();
      break;
    case FieldType::kReal:
      if (v.is_string()) {
        const double d = RealFromJson(v);
        if (std::isnan(d)) refuse();
        v = d;
      }
      if (!v.is_number()) refuse();
      v = v.get<double>();
      break;
    case FieldType::kJson:
      break;
  }
  slot = std::move(v);
}

const std::vector<std::string>& HistoryColumns() {
  static const std::vector<std::string> columns = {"iteration",
                                                   "objective",
                                                   "primal_infeasibility",
                                                   "dual_infeasibility",
                                                   "mu",
                                                   "primal_step",
                                                   "dual_step",
                                                   "regularization"};
  return columns;
}

nlohmann::json FieldsToJson(const RunRecord& record,
                            std::initializer_list<FieldOrigin> origins) {
  nlohmann::json j = nlohmann::json::object();
  for (const FieldSpec& f : RunFields()) {
    bool wanted = false;
    for (FieldOrigin o : origins) wanted |= o == f.origin;
    if (!wanted) continue;
    j[f.name] = f.type == FieldType::kReal ? WriteReal(record[f.field])
                                           : record[f.field];
  }
  return j;
}

nlohmann::json RecordToJson(const RunRecord& record,
                            std::initializer_list<FieldOrigin> origins) {
  nlohmann::json j = FieldsToJson(record, origins);
  auto num = [](double v) {
    return WriteReal(std::isnan(v) ? nlohmann::json() : nlohmann::json(v));
  };
  nlohmann::json history = nlohmann::json::array();
  for (const IterationRecord& h : record.history) {
    history.push_back({h.iteration, num(h.objective),
                       num(h.primal_infeasibility), num(h.dual_infeasibility),
                       num(h.mu), num(h.primal_step), num(h.dual_step),
                       num(h.regularization)});
  }
  j["history_columns"] = HistoryColumns();
  j["history"] = std::move(history);
  if (!record.trajectory.is_null()) j["trajectory"] = record.trajectory;
  return j;
}

RunRecord RecordFromJson(const nlohmann::json& j) {
  if (!j.is_object()) {
    throw std::invalid_argument("run record: not a JSON object");
  }
  RunRecord r;
  for (const auto& [key, value] : j.items()) {
    if (std::optional<Field> f = FindField(key)) r.Set(*f, value);
  }
  auto h = j.find("history");
  if (h != j.end() && h->is_array()) {
    const auto num = RealFromJson;
    for (const nlohmann::json& row : *h) {
      if (!row.is_array() || row.size() != HistoryColumns().size() ||
          !row[0].is_number_integer()) {
        throw std::invalid_argument(
            "run record: a history row is not [iteration, objective, "
            "primal_infeasibility, dual_infeasibility, mu, primal_step, "
            "dual_step, regularization]");
      }
      IterationRecord rec;
      rec.iteration = row[0].get<int>();
      rec.objective = num(row[1]);
      rec.primal_infeasibility = num(row[2]);
      rec.dual_infeasibility = num(row[3]);
      rec.mu = num(row[4]);
      rec.primal_step = num(row[5]);
      rec.dual_step = num(row[6]);
      rec.regularization = num(row[7]);
      r.history.push_back(rec);
    }
  }
  auto t = j.find("trajectory");
  if (t != j.end() && t->is_object()) r.trajectory = *t;
  return r;
}

RunRecord FailureRecord(const std::string& status, const std::string& message) {
  RunRecord r;
  r.Set(Field::status, status);
  r.Set(Field::native_message, message);
  r.Set(Field::error, message);
  return r;
}

}  // namespace trajbench::host
