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

TEST(Verdict, RecordedVerdictFallsBackOnTheStatus) {
  EXPECT_EQ(RecordedVerdict({{"status", "solved"}, {"verdict", "infeasible"}}),
            "infeasible");
  EXPECT_EQ(RecordedVerdict({{"status", "timeout"}}), "failed");
  EXPECT_EQ(RecordedVerdict({{"status", "skipped"}}), "skipped");
}

}  // namespace
}  // namespace trajbench::host
