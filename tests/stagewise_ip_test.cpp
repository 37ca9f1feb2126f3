// stagewise-ip against ipopt on staged NLPs: the same status and objective
// (1e-6 relative) on the same transcription and grid, its multipliers
// certified by the harness, and the dense fallback on single shooting.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "host/run.h"
#include "test_util.h"

namespace trajbench::host {
namespace {

struct Cell {
  std::string problem, transcription;
  int intervals;
};

class StagewiseIp : public ::testing::TestWithParam<Cell> {};

RunResult RunCellWith(const Cell& c, const std::string& solver) {
  RunSpec spec;
  spec.problem.name = c.problem;
  spec.transcription.name = c.transcription;
  spec.solver.name = solver;
  spec.intervals = c.intervals;
  return RunOne(testing::BuildRegistry(), spec);
}

TEST_P(StagewiseIp, ReachesIpoptsObjective) {
  const RunResult ipopt = RunCellWith(GetParam(), "ipopt");
  const RunResult ours = RunCellWith(GetParam(), "stagewise-ip");
  ASSERT_EQ(ipopt.status, SolveStatus::kSolved) << ipopt.native_message;
  EXPECT_EQ(ours.status, SolveStatus::kSolved) << ours.native_message;
  EXPECT_NEAR(ours.objective, ipopt.objective,
              1e-6 * std::max(1.0, std::abs(ipopt.objective)));
  EXPECT_TRUE(ours.certified)
      << "stationarity " << ours.kkt.stationarity << ", complementarity "
      << ours.kkt.complementarity;
  EXPECT_EQ(ours.kkt.multipliers, "solver");
}

// A state constraint (bryson-denham), a free final time with a singular arc
// (goddard-rocket), path constraints (cartpole's are bounds), and single
// shooting through the dense fallback.
INSTANTIATE_TEST_SUITE_P(
    Cells, StagewiseIp,
    ::testing::Values(Cell{"cartpole", "hermite-simpson", 40},
                      Cell{"cartpole", "multiple-shooting", 40},
                      Cell{"bryson-denham", "orthogonal-collocation", 10},
                      Cell{"goddard-rocket", "multiple-shooting", 20},
                      Cell{"goddard-rocket", "hermite-simpson", 20},
                      Cell{"pendulum-swingup", "direct-transcription", 40},
                      Cell{"dubins-car", "single-shooting", 40}),
    [](const ::testing::TestParamInfo<Cell>& info) {
      std::string s = info.param.problem + "_" + info.param.transcription;
      for (char& c : s) {
        if (c == '-') c = '_';
      }
      return s;
    });

// Without a stage view and beyond dense_max, the NLP is skipped, with the
// reason.
TEST(StagewiseIpSkips, ANlpWithoutStagesBeyondDenseMax) {
  RunSpec spec;
  spec.problem.name = "cartpole";
  spec.transcription.name = "single-shooting";
  spec.solver.name = "stagewise-ip";
  spec.solver.options = {{"dense_max", "10"}};
  spec.intervals = 20;
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSkipped);
  EXPECT_NE(r.native_message.find("no stage view"), std::string::npos)
      << r.native_message;
  EXPECT_NE(r.native_message.find("dense_max = 10"), std::string::npos)
      << r.native_message;
}

}  // namespace
}  // namespace trajbench::host
