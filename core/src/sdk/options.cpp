#include "trajbench/options.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <set>

#include "trajbench/numbers.h"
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

// A bound as the user reads it: integers without a decimal point, reals in
// their shortest exact form.
std::string BoundText(double b) {
  if (std::isinf(b)) return b > 0 ? "inf" : "-inf";
  if (b == std::floor(b) && std::fabs(b) < 1e15) {
    return std::to_string(static_cast<long long>(b));
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", b);
  for (int precision = 1; precision < 17; ++precision) {
    char shorter[32];
    std::snprintf(shorter, sizeof shorter, "%.*g", precision, b);
    if (ParseReal(shorter) == b) return shorter;
  }
  return buf;
}

bool InRange(const OptionSpec& spec, double v) {
  const bool above = spec.minimum_open ? v > spec.minimum : v >= spec.minimum;
  const bool below = spec.maximum_open ? v < spec.maximum : v <= spec.maximum;
  return above && below;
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

std::string OptionRangeText(const OptionSpec& spec) {
  const bool low = std::isfinite(spec.minimum);
  const bool high = std::isfinite(spec.maximum);
  if (low && high) {
    return "in " + std::string(spec.minimum_open ? "(" : "[") +
           BoundText(spec.minimum) + ", " + BoundText(spec.maximum) +
           (spec.maximum_open ? ")" : "]");
  }
  if (low) {
    return (spec.minimum_open ? "above " : "at least ") +
           BoundText(spec.minimum);
  }
  if (high) {
    return (spec.maximum_open ? "below " : "at most ") +
           BoundText(spec.maximum);
  }
  return "";
}

std::string CheckOptionValue(const OptionSpec& spec, const std::string& value) {
  std::string expected;
  std::optional<double> number;
  switch (spec.type) {
    case OptionType::kBool: {
      bool b;
      if (ParseBool(value, &b)) return "";
      expected = "a bool (true/false, 1/0, yes/no, on/off)";
      break;
    }
    case OptionType::kInt:
      if (const std::optional<int> i = ParseInt(value)) number = *i;
      expected = "an integer";
      break;
    case OptionType::kDouble:
      number = ParseReal(value);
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
  if (number) {
    if (InRange(spec, *number)) return "";
    return "value " + value + " out of range for option '" + spec.name +
           "': must be " + OptionRangeText(spec);
  }
  const std::string range = OptionRangeText(spec);
  return "malformed value '" + value + "' for option '" + spec.name +
         "': expected " + expected + (range.empty() ? "" : " " + range);
}

Options Options::Resolve(
    const std::vector<OptionSpec>& specs,
    const std::vector<std::pair<std::string, std::string>>& overrides,
    bool accept_extra) {
  Options out;
  for (const OptionSpec& s : specs) {
    // A default outside its own declaration is the plugin's error; caught
    // here, it names the plugin's option rather than failing later.
    const std::string why = CheckOptionValue(s, s.default_value);
    if (!why.empty()) throw OptionError("declared default: " + why);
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
  const std::optional<int> i = ParseInt(Raw(name));
  if (!i) throw OptionError("option '" + name + "' is not an integer");
  return *i;
}

double Options::GetDouble(const std::string& name) const {
  const std::optional<double> d = ParseReal(Raw(name));
  if (!d) throw OptionError("option '" + name + "' is not a number");
  return *d;
}

const std::string& Options::GetString(const std::string& name) const {
  return Raw(name);
}

}  // namespace trajbench
