// The one definition of success (host/verdict.h), case by case.
#include "host/verdict.h"

#include <gtest/gtest.h>

#include <cmath>

namespace trajbench::host {
namespace {

Verdict Judge(const char* status, bool feasible, std::optional<bool> certified,
              double gap = NAN, double gap_tolerance = NAN) {
  return JudgeRun({status, feasible, certified, gap, gap_tolerance});
}

TEST(Verdict, InOrderOfWhatFailsFirst) {
  EXPECT_EQ(Judge("skipped", false, std::nullopt), Verdict::kSkipped);
  EXPECT_EQ(Judge("iteration_limit", true, true), Verdict::kFailed);
  EXPECT_EQ(Judge("timeout", false, std::nullopt), Verdict::kFailed);
  EXPECT_EQ(Judge("solved", false, true), Verdict::kInfeasible);
  EXPECT_EQ(Judge("solved", true, false), Verdict::kUncertified);
  // No certificate computed never certifies.
  EXPECT_EQ(Judge("acceptable", true, std::nullopt), Verdict::kUncertified);
  EXPECT_EQ(Judge("solved", true, true), Verdict::kSuccess);
  EXPECT_EQ(Judge("acceptable", true, true), Verdict::kSuccess);
}

// The gap is judged only where the suite sets a tolerance and the problem
// has a reference (a NaN gap).
TEST(Verdict, BeyondTheGapToleranceIsALocalOptimum) {
  EXPECT_EQ(Judge("solved", true, true, 0.12, 1e-3), Verdict::kLocalOptimum);
  EXPECT_EQ(Judge("solved", true, true, -0.12, 1e-3), Verdict::kLocalOptimum);
  EXPECT_EQ(Judge("solved", true, true, 5e-4, 1e-3), Verdict::kSuccess);
  EXPECT_EQ(Judge("solved", true, true, 0.12), Verdict::kSuccess);
  EXPECT_EQ(Judge("solved", true, true, NAN, 1e-3), Verdict::kSuccess);
  // An uncertified point is not promoted to a local optimum.
  EXPECT_EQ(Judge("solved", true, false, 0.12, 1e-3), Verdict::kUncertified);
}

// The worker's verdict is kept; a record the runner made (timeout, skip)
// is judged from its status; success follows the verdict either way.
TEST(Verdict, CompleteVerdictKeepsTheWorkersAndJudgesTheRunnersOwn) {
  auto complete = [](const std::string& status, const std::string& verdict) {
    RunRecord r;
    r.Set(Field::status, status);
    if (!verdict.empty()) r.Set(Field::verdict, verdict);
    CompleteVerdict(&r);
    return std::make_pair(r.Text(Field::verdict), r.Flag(Field::success));
  };
  EXPECT_EQ(complete("solved", "infeasible"),
            std::make_pair(std::string("infeasible"), false));
  EXPECT_EQ(complete("solved", "success"),
            std::make_pair(std::string("success"), true));
  EXPECT_EQ(complete("timeout", ""),
            std::make_pair(std::string("failed"), false));
  EXPECT_EQ(complete("skipped", ""),
            std::make_pair(std::string("skipped"), false));
}

}  // namespace
}  // namespace trajbench::host
