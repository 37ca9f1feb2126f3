// The multipliers in time (TranscribedNlp::ToDuals, Nlp::InitialMultipliers):
// a solution's multipliers mapped onto a finer grid of the same
// transcription come close to the finer grid's own, and make its KKT
// stationarity at the interpolated point small.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "host/loader.h"
#include "test_util.h"
#include "trajbench/kkt.h"
#include "trajbench/solver.h"
#include "trajbench/transcription.h"

namespace trajbench {
namespace {

using host::Registry;

struct Case {
  std::string problem;
  std::string transcription;
  host::OptionList options;
  int intervals;
};

std::string Name(const ::testing::TestParamInfo<Case>& info) {
  std::string s = info.param.problem + "_" + info.param.transcription;
  for (const auto& [k, v] : info.param.options) s += "_" + v;
  std::replace(s.begin(), s.end(), '-', '_');
  return s;
}

struct Solved {
  std::unique_ptr<TranscribedNlp> nlp;
  SolveResult result;
};

class DualMap : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    const Registry& registry = testing::BuildRegistry();
    problem_ = Registry::Create<Problem>(
        registry.Require(PluginKind::kProblem, GetParam().problem), {});
    transcription_ = Registry::Create<Transcription>(
        registry.Require(PluginKind::kTranscription, GetParam().transcription),
        GetParam().options);
    solver_ = Registry::Create<Solver>(
        registry.Require(PluginKind::kSolver, "ipopt"), {});
  }

  Solved Solve(int intervals, const Trajectory& guess) {
    std::string error;
    Solved s;
    s.nlp.reset(transcription_->Transcribe(*problem_, Grid::Uniform(intervals),
                                           guess, &error));
    EXPECT_NE(s.nlp, nullptr) << error;
    if (s.nlp == nullptr) return s;
    SolveSettings settings;
    solver_->Solve(*s.nlp, settings, &s.result);
    EXPECT_EQ(s.result.status, SolveStatus::kSolved) << s.result.native_message;
    return s;
  }

  host::Instance<Problem> problem_;
  host::Instance<Transcription> transcription_;
  host::Instance<Solver> solver_;
};

double MaxAbs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::abs(x));
  return m;
}

double MaxDiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(a[i] - b[i]));
  return m;
}

TEST_P(DualMap, CarriesTheMultipliersOntoAFinerGrid) {
  const ProblemInfo& info = problem_->info();
  const int n = GetParam().intervals;
  const Trajectory start = DefaultGuess(
      info, Grid::Uniform(n).Times(info.initial_time, info.final_time));
  const Solved coarse = Solve(n, start);
  ASSERT_NE(coarse.nlp, nullptr);
  Trajectory warm;
  ASSERT_EQ(coarse.nlp->ToTrajectory(coarse.result.z.data(), &warm),
            EvalStatus::kOk);
  ASSERT_TRUE(coarse.nlp->ToDuals(coarse.result.z.data(),
                                  coarse.result.multipliers, &warm.duals));

  // The same grid: the map returns the multipliers it was given.
  {
    std::string error;
    std::unique_ptr<TranscribedNlp> same(
        transcription_->Transcribe(*problem_, Grid::Uniform(n), warm, &error));
    ASSERT_NE(same, nullptr) << error;
    Multipliers m;
    ASSERT_TRUE(same->InitialMultipliers(&m));
    const std::vector<double>& lambda = coarse.result.multipliers.constraints;
    EXPECT_LT(MaxDiff(m.constraints, lambda), 1e-8 * MaxAbs(lambda));
  }

  // Twice as many intervals: the mapped multipliers against the fine
  // grid's own, and the stationarity they give at the interpolated point.
  const Solved fine = Solve(2 * n, warm);
  ASSERT_NE(fine.nlp, nullptr);
  Multipliers mapped;
  ASSERT_TRUE(fine.nlp->InitialMultipliers(&mapped));
  const std::vector<double>& own = fine.result.multipliers.constraints;
  ASSERT_EQ(mapped.constraints.size(), own.size());
  const double relative = MaxDiff(mapped.constraints, own) / MaxAbs(own);
  std::vector<double> z0(fine.nlp->dims().n);
  fine.nlp->InitialPoint(z0.data());
  const KktResiduals with = ComputeKkt(*fine.nlp, z0.data(), &mapped, 0);
  Multipliers zero = mapped;
  std::fill(zero.constraints.begin(), zero.constraints.end(), 0.0);
  std::fill(zero.lower.begin(), zero.lower.end(), 0.0);
  std::fill(zero.upper.begin(), zero.upper.end(), 0.0);
  const KktResiduals without = ComputeKkt(*fine.nlp, z0.data(), &zero, 0);
  std::printf(
      "%s %s: mapped multipliers %.2e relative to the fine grid's; "
      "stationarity at the fine grid's initial point %.2e (mapped) vs %.2e "
      "(zero)\n",
      GetParam().problem.c_str(), GetParam().transcription.c_str(), relative,
      with.stationarity, without.stationarity);
  EXPECT_LT(relative, 0.1);
  EXPECT_LT(with.stationarity, 0.1 * without.stationarity);
}

// Smooth solutions. (On bryson-denham, a state constraint of order two,
// the discrete multipliers themselves converge slowly: forward Euler's
// multipliers of the x_1 defects are -23.0 at N = 40 and -20.2 at N = 80 on
// the first arc, where the costate is 2 / (9 l^2) = 18 (Bryson and Ho
// 1975, sec. 3.11), so no map across grids comes within 10 % there.)
INSTANTIATE_TEST_SUITE_P(
    Collocation, DualMap,
    ::testing::Values(Case{"brachistochrone", "hermite-simpson", {}, 20},
                      Case{"brachistochrone", "direct-transcription", {}, 40},
                      Case{"brachistochrone",
                           "direct-transcription",
                           {{"rule", "euler-forward"}},
                           40},
                      Case{"brachistochrone", "orthogonal-collocation", {}, 5},
                      Case{"goddard-rocket", "hermite-simpson", {}, 40},
                      Case{"goddard-rocket", "orthogonal-collocation", {}, 10}),
    Name);

// Legendre-Gauss and -Lobatto: more blocks than rate sites (Gauss's end
// rows, Lobatto's collocated interval ends), so the rates do not determine
// the block multipliers, and the NLP gives no Duals. And Duals of the
// wrong widths give no initial multipliers.
TEST(DualMapWithout, GaussLobattoAndDualsOfAnotherShape) {
  const Registry& registry = testing::BuildRegistry();
  auto problem = Registry::Create<Problem>(
      registry.Require(PluginKind::kProblem, "brachistochrone"), {});
  auto solver = Registry::Create<Solver>(
      registry.Require(PluginKind::kSolver, "ipopt"), {});
  const ProblemInfo& info = problem->info();
  const Trajectory start = DefaultGuess(
      info, Grid::Uniform(5).Times(info.initial_time, info.final_time));
  for (const char* scheme : {"gauss", "lobatto"}) {
    auto transcription = Registry::Create<Transcription>(
        registry.Require(PluginKind::kTranscription, "orthogonal-collocation"),
        {{"scheme", scheme}});
    std::string error;
    std::unique_ptr<TranscribedNlp> nlp(
        transcription->Transcribe(*problem, Grid::Uniform(5), start, &error));
    ASSERT_NE(nlp, nullptr) << error;
    SolveResult result;
    solver->Solve(*nlp, SolveSettings{}, &result);
    ASSERT_EQ(result.status, SolveStatus::kSolved) << scheme;
    ASSERT_FALSE(result.multipliers.empty());
    Duals duals;
    EXPECT_FALSE(nlp->ToDuals(result.z.data(), result.multipliers, &duals))
        << scheme;
  }
  auto radau = Registry::Create<Transcription>(
      registry.Require(PluginKind::kTranscription, "orthogonal-collocation"),
      {});
  Trajectory guess = start;
  guess.duals.costate = {
      info.nx() + 1, {0.0, 1.0}, std::vector<double>(2 * (info.nx() + 1), 1.0)};
  guess.duals.first.assign(info.nx() + info.nu(), 0.0);
  guess.duals.last.assign(info.nx() + info.nu(), 0.0);
  std::string error;
  std::unique_ptr<TranscribedNlp> nlp(
      radau->Transcribe(*problem, Grid::Uniform(5), guess, &error));
  ASSERT_NE(nlp, nullptr) << error;
  Multipliers m;
  EXPECT_FALSE(nlp->InitialMultipliers(&m));
}

}  // namespace
}  // namespace trajbench
