#include "host/verdict.h"

namespace trajbench::host {

std::string_view VerdictName(Verdict v) {
  switch (v) {
    case Verdict::kSuccess:
      return "success";
    case Verdict::kLocalOptimum:
      return "local_optimum";
    case Verdict::kUncertified:
      return "uncertified";
    case Verdict::kInfeasible:
      return "infeasible";
    case Verdict::kFailed:
      return "failed";
    case Verdict::kSkipped:
      return "skipped";
  }
  return "failed";
}

Verdict JudgeRun(const VerdictInputs& in) {
  if (in.status == "skipped") return Verdict::kSkipped;
  if (in.status != "solved" && in.status != "acceptable") {
    return Verdict::kFailed;
  }
  if (!in.feasible) return Verdict::kInfeasible;
  if (!in.certified.value_or(false)) return Verdict::kUncertified;
  // Separated from failures as OptimalControlProblems.jl separates local
  // optima: the gap is judged only where the suite asks for it.
  if (!std::isnan(in.gap_tolerance) &&
      !(std::abs(in.objective_gap) <= in.gap_tolerance)) {
    // A NaN gap with a tolerance set means no reference: nothing to judge.
    if (!std::isnan(in.objective_gap)) return Verdict::kLocalOptimum;
  }
  return Verdict::kSuccess;
}

void CompleteVerdict(RunRecord* record) {
  if (!record->Text(Field::verdict).empty()) {
    record->Set(Field::success,
                record->Text(Field::verdict) == VerdictName(Verdict::kSuccess));
    return;
  }
  // VerdictInputs holds a view: the status must outlive it.
  const std::string status = record->Text(Field::status);
  VerdictInputs in;
  in.status = status;
  const Verdict v = JudgeRun(in);
  record->Set(Field::verdict, std::string(VerdictName(v)));
  record->Set(Field::success, v == Verdict::kSuccess);
}

}  // namespace trajbench::host
