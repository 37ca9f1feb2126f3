// What a plugin says about itself: kind, name, versions, capabilities and
// options. Every plugin class has `static PluginMeta Meta();`.
#ifndef TRAJBENCH_PLUGIN_META_H_
#define TRAJBENCH_PLUGIN_META_H_

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "trajbench/options.h"

namespace trajbench {

enum class PluginKind : int32_t {
  kProblem = 1,
  kTranscription = 2,
  kSolver = 3,
  kInitializer = 4,
};
std::string_view PluginKindName(PluginKind kind);

// Capability bits (PluginMeta::capabilities). A transcription or solver
// declares what it supports; the host asks before running a cell and
// records an unsupported one as skipped, with the reason.
enum Capability : uint64_t {
  kSupportsFreeFinalTime = 1u << 0,
  kSupportsPathConstraints = 1u << 1,
  kSupportsBounds = 1u << 2,
  kNeedsExactHessian = 1u << 3,       // Solver: fails without a Hessian.
  kNeedsDenseDerivatives = 1u << 4,   // Solver: densifies Jacobians.
  kProvidesHessian = 1u << 5,         // Transcription: exact Hessians.
  kNeedsFixedInitialState = 1u << 6,  // Transcription: x(t_0) fully fixed.
};

// The reason an extra option is invalid, or empty if it is valid.
using ExtraOptionValidator = std::string (*)(const std::string& key,
                                             const std::string& value);

struct PluginMeta {
  PluginKind kind = PluginKind::kProblem;  // Filled in by the SDK.
  std::string name;                        // Unique per kind, kebab-case.
  std::string version;                     // Of the plugin.
  std::string backend_version;             // E.g. "Ipopt 3.11.9"; or empty.
  std::string description;
  uint64_t capabilities = 0;
  std::vector<OptionSpec> options;
  // Keys not in `options` go to this validator if set, and are rejected
  // otherwise.
  ExtraOptionValidator validate_extra_option = nullptr;
  // Largest problem (NLP variables) the plugin accepts; 0 = no limit.
  int64_t max_variables = 0;
};

}  // namespace trajbench

#endif  // TRAJBENCH_PLUGIN_META_H_
