#include "trajbench/status.h"

#include <array>
#include <utility>

namespace trajbench {
namespace {
constexpr std::array<std::pair<SolveStatus, std::string_view>, 12> kNames = {{
    {SolveStatus::kSolved, "solved"},
    {SolveStatus::kAcceptable, "acceptable"},
    {SolveStatus::kInfeasible, "infeasible"},
    {SolveStatus::kIterationLimit, "iteration_limit"},
    {SolveStatus::kTimeLimit, "time_limit"},
    {SolveStatus::kDiverged, "diverged"},
    {SolveStatus::kEvalError, "eval_error"},
    {SolveStatus::kSkipped, "skipped"},
    {SolveStatus::kCrashed, "crashed"},
    {SolveStatus::kTimeout, "timeout"},
    {SolveStatus::kOutOfMemory, "out_of_memory"},
    {SolveStatus::kError, "error"},
}};
}  // namespace

std::string_view SolveStatusName(SolveStatus status) {
  for (const auto& [s, name] : kNames) {
    if (s == status) return name;
  }
  return "error";
}

std::optional<SolveStatus> SolveStatusFromName(std::string_view name) {
  for (const auto& [s, n] : kNames) {
    if (n == name) return s;
  }
  return std::nullopt;
}

}  // namespace trajbench
