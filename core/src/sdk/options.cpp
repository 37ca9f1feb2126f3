#include "trajbench/options.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <set>

#include "trajbench/plugin_meta.h"

namespace trajbench {
namespace {

bool ParseBool(const std::string& v, bool* out) {
  if (v == "true" || v == "1" || v == "yes" || v == "on") {
    *out = true;
    return true;
  }
  if (v == "false" || v == "0" || v == "no" || v == "off") {
    *out = false;
    return true;
  }
  return false;
}

bool ParseInt(const std::string& v, int* out) {
  if (v.empty()) return false;
  char* end = nullptr;
  errno = 0;
  long x = std::strtol(v.c_str(), &end, 10);
  if (errno != 0 || *end != '\0' || x < INT32_MIN || x > INT32_MAX) {
    return false;
  }
  *out = static_cast<int>(x);
  return true;
}

bool ParseDouble(const std::string& v, double* out) {
  if (v.empty()) return false;
  char* end = nullptr;
  errno = 0;
  double x = std::strtod(v.c_str(), &end);
  if (errno != 0 || *end != '\0' || std::isnan(x)) return false;
  *out = x;
  return true;
}

}  // namespace

std::string_view OptionTypeName(OptionType type) {
  switch (type) {
    case OptionType::kBool:
      return "bool";
    case OptionType::kInt:
      return "int";
    case OptionType::kDouble:
      return "double";
    case OptionType::kString:
      return "string";
  }
  return "string";
}

OptionType OptionTypeFromName(std::string_view name) {
  if (name == "bool") return OptionType::kBool;
  if (name == "int") return OptionType::kInt;
  if (name == "double") return OptionType::kDouble;
  if (name == "string") return OptionType::kString;
  throw OptionError("unknown option type '" + std::string(name) + "'");
}

std::string_view PluginKindName(PluginKind kind) {
  switch (kind) {
    case PluginKind::kProblem:
      return "problem";
    case PluginKind::kTranscription:
      return "transcription";
    case PluginKind::kSolver:
      return "solver";
    case PluginKind::kInitializer:
      return "initializer";
  }
  return "unknown";
}

std::string CheckOptionValue(const OptionSpec& spec, const std::string& value) {
  bool b;
  int i;
  double d;
  std::string expected;
  switch (spec.type) {
    case OptionType::kBool:
      if (ParseBool(value, &b)) return "";
      expected = "a bool (true/false, 1/0, yes/no, on/off)";
      break;
    case OptionType::kInt:
      if (ParseInt(value, &i)) return "";
      expected = "an integer";
      break;
    case OptionType::kDouble:
      if (ParseDouble(value, &d)) return "";
      expected = "a number";
      break;
    case OptionType::kString:
      if (spec.choices.empty() ||
          std::find(spec.choices.begin(), spec.choices.end(), value) !=
              spec.choices.end()) {
        return "";
      }
      expected = "one of";
      for (const std::string& c : spec.choices) expected += " '" + c + "'";
      break;
  }
  return "malformed value '" + value + "' for option '" + spec.name +
         "': expected " + expected;
}

Options Options::Resolve(
    const std::vector<OptionSpec>& specs,
    const std::vector<std::pair<std::string, std::string>>& overrides,
    bool accept_extra) {
  Options out;
  for (const OptionSpec& s : specs) {
    out.values_[s.name] = s.default_value;
    out.types_[s.name] = s.type;
  }
  for (const auto& [key, value] : overrides) {
    auto it = std::find_if(specs.begin(), specs.end(),
                           [&](const OptionSpec& s) { return s.name == key; });
    if (it == specs.end()) {
      if (accept_extra) {
        out.extras_.emplace_back(key, value);
        continue;
      }
      std::string known;
      for (const OptionSpec& s : specs)
        known += (known.empty() ? "" : ", ") + s.name;
      throw OptionError("unknown option '" + key +
                        "' (known: " + (known.empty() ? "none" : known) + ")");
    }
    std::string why = CheckOptionValue(*it, value);
    if (!why.empty()) throw OptionError(why);
    out.values_[key] = value;
  }
  return out;
}

const std::string& Options::Raw(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end())
    throw OptionError("undeclared option '" + name + "'");
  return it->second;
}

bool Options::Has(const std::string& name) const {
  return values_.count(name) != 0;
}

bool Options::GetBool(const std::string& name) const {
  bool b = false;
  if (!ParseBool(Raw(name), &b))
    throw OptionError("option '" + name + "' is not a bool");
  return b;
}

int Options::GetInt(const std::string& name) const {
  int i = 0;
  if (!ParseInt(Raw(name), &i))
    throw OptionError("option '" + name + "' is not an integer");
  return i;
}

double Options::GetDouble(const std::string& name) const {
  double d = 0;
  if (!ParseDouble(Raw(name), &d))
    throw OptionError("option '" + name + "' is not a number");
  return d;
}

const std::string& Options::GetString(const std::string& name) const {
  return Raw(name);
}

}  // namespace trajbench
