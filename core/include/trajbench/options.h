// Named, typed plugin options.
//
// Every plugin declares its options (name, type, default, description, and
// the allowed values: choices for strings, an interval for numbers) in its
// metadata, so that the host can list them, reject unknown keys and malformed
// values before it creates anything, and record every value, defaults
// included, with the results. A plugin that wraps a library with its own
// option registry (Ipopt) may also accept keys it does not list; it then
// validates them itself (PluginMeta::validate_extra_option).
#ifndef TRAJBENCH_OPTIONS_H_
#define TRAJBENCH_OPTIONS_H_

#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace trajbench {

enum class OptionType { kBool, kInt, kDouble, kString };

struct OptionSpec {
  std::string name;
  OptionType type = OptionType::kString;
  std::string default_value;
  std::string description;
  // For kString: the allowed values; empty means any string.
  std::vector<std::string> choices = {};
  // For kInt and kDouble: the allowed interval, closed at a bound unless
  // that bound is marked open; an infinite bound leaves that side free.
  // The host checks it when a suite is loaded and before `solve` creates
  // the plugin, so a plugin need not check it again.
  double minimum = -std::numeric_limits<double>::infinity();
  double maximum = std::numeric_limits<double>::infinity();
  bool minimum_open = false;  // value > minimum instead of >= minimum.
  bool maximum_open = false;  // value < maximum instead of <= maximum.
};

// The allowed interval of a numeric option in words ("at least 1",
// "in (0, 0.5)"), or "" if it is unbounded.
std::string OptionRangeText(const OptionSpec& spec);

// Thrown (inside plugins and the host, never across the boundary) for an
// unknown key or a malformed value. what() names the key and the value.
class OptionError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

std::string_view OptionTypeName(OptionType type);
OptionType OptionTypeFromName(std::string_view name);  // throws OptionError

// Returns an empty string if `value` is a valid value of `spec` (its type,
// its choices, its interval), otherwise a message that names the key, the
// value and what was expected.
std::string CheckOptionValue(const OptionSpec& spec, const std::string& value);

// The resolved options of one plugin instance: every declared option with
// its value (the default unless overridden), plus accepted extra keys.
// Immutable once built; cheap to copy.
class Options {
 public:
  Options() = default;

  // Validates `overrides` against `specs`. Keys not in `specs` are kept as
  // extras if `accept_extra` is true and rejected otherwise.
  // Throws OptionError naming the first offending key.
  static Options Resolve(
      const std::vector<OptionSpec>& specs,
      const std::vector<std::pair<std::string, std::string>>& overrides,
      bool accept_extra);

  bool GetBool(const std::string& name) const;
  int GetInt(const std::string& name) const;
  double GetDouble(const std::string& name) const;
  const std::string& GetString(const std::string& name) const;
  bool Has(const std::string& name) const;

  // Declared options, resolved, sorted by name.
  const std::map<std::string, std::string>& values() const { return values_; }
  // Accepted keys that the plugin does not declare, in the order given.
  const std::vector<std::pair<std::string, std::string>>& extras() const {
    return extras_;
  }

 private:
  const std::string& Raw(const std::string& name) const;

  std::map<std::string, std::string> values_;
  std::map<std::string, OptionType> types_;
  std::vector<std::pair<std::string, std::string>> extras_;
};

}  // namespace trajbench

#endif  // TRAJBENCH_OPTIONS_H_
