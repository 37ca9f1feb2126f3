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

// Capability bits (PluginMeta::capabilities). Before it runs a cell the
// host compares them with the problem and with each other
// (host::CapabilityGap) and records a cell that cannot run as skipped, with
// the reason. What each kind declares, and what the host checks:
//
//   bit                       declared by    checked against
//   kSupportsFreeFinalTime    transcription  ProblemInfo::free_final_time
//   kSupportsPathConstraints  transcription  ProblemInfo::num_path > 0
//   kNeedsFixedInitialState   transcription  x0_lower == x0_upper, each state
//   kProvidesHessian          transcription  a solver's kNeedsExactHessian
//   kNeedsExactHessian        solver         the transcription's
//                                            kProvidesHessian
//   kSupportsBounds           transcription  informational (listed only)
//   kNeedsDenseDerivatives    solver         informational; with it declare
//                                            PluginMeta::max_variables, which
//                                            the host checks against the
//                                            NLP's size
//
// A solver sees an NLP, never the problem: the problem-level bits
// (kSupportsFreeFinalTime, kSupportsPathConstraints, kSupportsBounds) mean
// nothing for it and the host ignores them there; a solver declares only
// kNeedsExactHessian and kNeedsDenseDerivatives (with max_variables), and
// must accept variable bounds and general constraints rows as nlp.h
// defines them. Problems and initializers declare no bits.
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
