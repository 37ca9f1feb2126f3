// Mesh refinement: the mesh error's aggregation and order, the h strategy's
// bisection, the settings' parser and its messages, and the loop end to end.
#include "host/refine.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "host/loader.h"
#include "host/metrics.h"
#include "host/run.h"
#include "test_util.h"

namespace trajbench::host {
namespace {

// HMesh where no interval's order is known yet (the first pass): it
// bisects.
Mesh Bisect(const Mesh& mesh, const std::vector<double>& errors,
            double tolerance, int max_intervals) {
  Lineage none;
  return HMesh(mesh, errors, {}, tolerance, max_intervals, &none);
}

TEST(HMesh, SplitsEveryIntervalAboveTheToleranceAndNoOther) {
  const Mesh mesh{{0, 0.25, 0.5, 1}, {}};
  const Mesh out = Bisect(mesh, {1e-3, 1e-9, 1e-5}, 1e-7, 100);
  EXPECT_EQ(out.tau, (std::vector<double>{0, 0.125, 0.25, 0.5, 0.75, 1}));
  EXPECT_TRUE(out.degrees.empty());
  // Per-interval degrees: the halves keep their interval's.
  const Mesh with = Bisect({{0, 0.5, 1}, {4, 7}}, {1e-9, 1e-3}, 1e-7, 100);
  EXPECT_EQ(with, (Mesh{{0, 0.5, 0.75, 1}, {4, 7, 7}}));
}

TEST(HMesh, TheLargestErrorsFirstWithinMaxIntervals) {
  const Mesh mesh{{0, 0.25, 0.5, 1}, {}};
  // Room for one more interval: the worst one (the last) is split.
  EXPECT_EQ(Bisect(mesh, {1e-5, 1e-9, 1e-3}, 1e-7, 4).tau,
            (std::vector<double>{0, 0.25, 0.5, 0.75, 1}));
  // No room: the mesh is returned as it is.
  EXPECT_EQ(Bisect(mesh, {1e-5, 1e-9, 1e-3}, 1e-7, 3), mesh);
  // Nothing above the tolerance: the same.
  EXPECT_EQ(Bisect(mesh, {1e-8, 1e-9, 1e-8}, 1e-7, 100), mesh);
}

TEST(HMesh, AnUnmeasuredErrorCountsAsTooLarge) {
  EXPECT_EQ(Bisect({{0, 1}, {}}, {NAN}, 1e-7, 100).tau,
            (std::vector<double>{0, 0.5, 1}));
}

// Betts' division by the observed order: each half of a bisected interval
// knows its parent's error, and the next pass divides it into
// ceil((e / tol)^(1/q)) pieces, 2 to 5.
TEST(HMesh, DividesByTheOrderObservedBetweenPasses) {
  Lineage lineage;
  const Mesh first = HMesh({{0, 1}, {}}, {1e-3}, {}, 1e-7, 100, &lineage);
  EXPECT_EQ(first.tau, (std::vector<double>{0, 0.5, 1}));
  EXPECT_EQ(lineage.pieces, (std::vector<int>{2, 2}));
  EXPECT_EQ(lineage.parent_error, (std::vector<double>{1e-3, 1e-3}));
  // Left half: 1e-3 -> 3.125e-5, q = log2(32) = 5, (3.125e-5 / 1e-7)^(1/5)
  // = 3.16: 4 pieces. Right half: 1e-3 -> 5e-4, q = 1, 5000: capped at 5.
  const Mesh second = HMesh(first, {3.125e-5, 5e-4}, {}, 1e-7, 100, &lineage);
  EXPECT_EQ(second.tau, (std::vector<double>{0, 0.125, 0.25, 0.375, 0.5, 0.6,
                                             0.7, 0.8, 0.9, 1}));
  EXPECT_EQ(lineage.pieces, (std::vector<int>{4, 4, 4, 4, 5, 5, 5, 5, 5}));
  // An interval within the tolerance keeps its lineage; one that the
  // order says needs little is still bisected; max_intervals caps pieces.
  Lineage l{{1e-3, 1e-3}, {2, 2}};
  const Mesh third = HMesh({{0, 0.5, 1}, {}}, {2e-7, 1e-8}, {}, 1e-7, 100, &l);
  EXPECT_EQ(third.tau, (std::vector<double>{0, 0.25, 0.5, 1}));
  EXPECT_EQ(l.pieces, (std::vector<int>{2, 2, 2}));
  EXPECT_EQ(l.parent_error, (std::vector<double>{2e-7, 2e-7, 1e-3}));
  Lineage capped{{1e-3}, {2}};
  EXPECT_EQ(HMesh({{0, 1}, {}}, {5e-4}, {}, 1e-7, 3, &capped).tau,
            (std::vector<double>{0, 1.0 / 3, 2.0 / 3, 1}));
}

// An interval whose bounds or path constraints fail between the points is
// refined whatever its error: h bisects it (its pieces' order unknown, as
// its error says nothing of it), ph bisects it at its degree instead of
// raising that.
TEST(HMesh, AViolatingIntervalIsBisectedWhateverItsError) {
  Lineage l{{1e-3, 1e-3}, {2, 2}};
  const Mesh out =
      HMesh({{0, 0.5, 1}, {}}, {1e-9, 1e-9}, {0, 1}, 1e-7, 100, &l);
  EXPECT_EQ(out.tau, (std::vector<double>{0, 0.5, 0.75, 1}));
  EXPECT_EQ(l.pieces, (std::vector<int>{2, 2, 2}));
  EXPECT_TRUE(std::isnan(l.parent_error[1]) && std::isnan(l.parent_error[2]));
  RefineSettings s;
  EXPECT_EQ(PhMesh({{0, 0.5, 1}, {9, 4}}, {1e-5, 1e-9}, {1, 0}, s),
            (Mesh{{0, 0.25, 0.5, 1}, {9, 9, 4}}));
}

// Patterson, Hager and Rao 2015: degree n + ceil(log_n(e / tol)), or
// max(ceil(that / N_min), 2) intervals of N_min beyond N_max.
TEST(PhMesh, RaisesTheDegreeOrSplitsBeyondTheLargest) {
  RefineSettings s;  // tolerance 1e-7, degrees 3 to 10.
  // log_4(1e-5 / 1e-7) = 3.32 -> 4 more degrees: 8, within 10.
  EXPECT_EQ(PhMesh({{0, 0.5, 1}, {4, 4}}, {1e-5, 1e-9}, {}, s),
            (Mesh{{0, 0.5, 1}, {8, 4}}));
  // log_4(1e-3 / 1e-7) = 6.64 -> 11 > 10: ceil(11 / 3) = 4 intervals of 3.
  EXPECT_EQ(PhMesh({{0, 0.5, 1}, {4, 4}}, {1e-9, 1e-3}, {}, s),
            (Mesh{{0, 0.5, 0.625, 0.75, 0.875, 1}, {4, 3, 3, 3, 3}}));
  // An error just above the tolerance still raises by one.
  EXPECT_EQ(PhMesh({{0, 1}, {5}}, {1.01e-7}, {}, s), (Mesh{{0, 1}, {6}}));
  // At most two intervals from a split of a small raise.
  s.max_degree = 4;
  EXPECT_EQ(PhMesh({{0, 1}, {4}}, {2e-7}, {}, s), (Mesh{{0, 0.5, 1}, {3, 3}}));
  // No room for the split: unchanged.
  s.max_intervals = 1;
  EXPECT_EQ(PhMesh({{0, 1}, {4}}, {2e-7}, {}, s), (Mesh{{0, 1}, {4}}));
  // Nothing above the tolerance: unchanged.
  EXPECT_EQ(PhMesh({{0, 1}, {4}}, {1e-8}, {}, s), (Mesh{{0, 1}, {4}}));
}

TEST(RefineSettings, ParsesItsKeysAndKeepsTheDefaults) {
  const RefineSettings s = ParseRefine("tolerance=1e-6,max_passes=4");
  EXPECT_EQ(s.tolerance, 1e-6);
  EXPECT_EQ(s.max_passes, 4);
  EXPECT_EQ(s.max_intervals, RefineSettings{}.max_intervals);
  EXPECT_EQ(s.strategy, "h");
  const RefineSettings d = ParseRefine("");
  EXPECT_EQ(d.tolerance, 1e-7);
  EXPECT_EQ(d.max_passes, 10);
  EXPECT_EQ(d.max_intervals, 2000);
  EXPECT_EQ(RefineSettings::FromJson(s.ToJson()).ToJson(), s.ToJson());
  const RefineSettings ph = ParseRefine("strategy=ph,max_degree=14");
  EXPECT_EQ(ph.min_degree, 3);
  EXPECT_EQ(ph.max_degree, 14);
  EXPECT_EQ(RefineSettings::FromJson(ph.ToJson()).max_degree, 14);
}

std::string ParseError(const std::string& text) {
  try {
    ParseRefine(text);
  } catch (const UsageError& e) {
    return e.what();
  }
  return "no error";
}

TEST(RefineSettings, BadInputNamesTheKey) {
  EXPECT_EQ(ParseError("tolerance=-1"),
            "--refine: key 'tolerance': '-1' is not a positive finite number");
  EXPECT_EQ(ParseError("tolerance=1e-7x"),
            "--refine: key 'tolerance': '1e-7x' is not a positive finite "
            "number");
  EXPECT_EQ(ParseError("max_passes=0"),
            "--refine: key 'max_passes': '0' is not an integer from 1 to "
            "1000000");
  EXPECT_EQ(ParseError("strategy=hp"),
            "--refine: key 'strategy': unknown strategy 'hp' (known: h, ph)");
  EXPECT_EQ(ParseError("passes=3"),
            "--refine: key 'passes': unknown key (known: tolerance, "
            "max_passes, max_intervals, strategy, min_degree, max_degree)");
  EXPECT_EQ(ParseError("strategy=ph,min_degree=8,max_degree=6"),
            "--refine: min_degree 8 is above max_degree 6");
  EXPECT_EQ(ParseError("tolerance"),
            "--refine: malformed term 'tolerance': expected KEY=VALUE");
}

// x(t) = 4t on knots 0, 0.25, ..., 1 (linear): w = max(|x|, |x'|) = 4.
TEST(MeshErrors, SumsTheTrajectorysIntervalsPerMeshIntervalOverBettsScale) {
  Trajectory t;
  t.nx = 1;
  t.nu = 1;
  t.t = {0, 0.25, 0.5, 0.75, 1};
  t.x = {0, 1, 2, 3, 4};
  t.u = {0, 0, 0, 0, 0};
  Metrics m;
  m.interval_defect = {1, 2, 3, 4};
  const std::vector<double> coarse = MeshErrors(t, m, {0, 0.5, 1});
  ASSERT_EQ(coarse.size(), 2u);
  EXPECT_DOUBLE_EQ(coarse[0], 3.0 / 5);
  EXPECT_DOUBLE_EQ(coarse[1], 7.0 / 5);
  const std::vector<double> fine = MeshErrors(t, m, t.t);
  EXPECT_EQ(fine, (std::vector<double>{0.2, 0.4, 0.6, 0.8}));
  // An unmeasured interval stays unmeasured (NaN), not 0.
  m.interval_defect[1] = NAN;
  const std::vector<double> gap = MeshErrors(t, m, {0, 0.5, 1});
  EXPECT_TRUE(std::isnan(gap[0]));
  EXPECT_DOUBLE_EQ(gap[1], 7.0 / 5);
  m.interval_defect.pop_back();  // Not one entry per interval and state.
  EXPECT_TRUE(MeshErrors(t, m, t.t).empty());
}

RunSpec Spec(const std::string& problem, const std::string& transcription,
             int intervals) {
  RunSpec spec;
  spec.problem.name = problem;
  spec.transcription.name = transcription;
  spec.solver.name = "ipopt";
  spec.intervals = intervals;
  return spec;
}

double MeshError(const std::string& transcription, int intervals) {
  const RunResult r = RunOne(testing::BuildRegistry(),
                             Spec("brachistochrone", transcription, intervals));
  EXPECT_EQ(r.status, SolveStatus::kSolved) << r.native_message;
  EXPECT_EQ(static_cast<int>(r.mesh_errors.size()), intervals);
  return r.mesh_error;
}

// The mesh error integrates the defect x~' - f over an interval: where the
// interpolant's derivative is accurate to O(h^q), it falls as h^(q + 1).
// Hermite-Simpson's cubic state has q = 3, the trapezoid's q = 2 (Betts
// 2010, 4.7.1). On the smooth brachistochrone, N = 10, 20, 40: measured
// 4.00 and 3.00.
TEST(MeshErrors, FallWithTheOrderOfTheMethodsInterpolant) {
  for (const auto& [transcription, order] :
       std::vector<std::pair<std::string, double>>{
           {"hermite-simpson", 4.0}, {"direct-transcription", 3.0}}) {
    const double e10 = MeshError(transcription, 10);
    const double e20 = MeshError(transcription, 20);
    const double e40 = MeshError(transcription, 40);
    EXPECT_NEAR(std::log2(e10 / e20), order, 0.3) << transcription;
    EXPECT_NEAR(std::log2(e20 / e40), order, 0.3) << transcription;
  }
}

TEST(Refine, ReachesItsToleranceOnAStateConstrainedProblem) {
  RunSpec spec = Spec("bryson-denham", "hermite-simpson", 10);
  spec.refine = RefineSettings{};
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_TRUE(r.refine->converged) << r.refine->stop;
  EXPECT_EQ(r.refine->stop, "tolerance");
  EXPECT_LE(r.mesh_error, 1e-7);
  EXPECT_EQ(r.verdict, Verdict::kSuccess);
  // The reference is J* = 4 (Bryson & Ho); Hermite-Simpson at N = 10 is off
  // by 1.2e-4, the refined run by far less.
  EXPECT_LT(std::abs(r.metrics.objective_gap), 1e-6);
  const nlohmann::json& passes = r.refine->passes;
  ASSERT_GE(passes.size(), 2u);
  EXPECT_EQ(passes[0]["intervals"], 10);
  for (size_t i = 1; i < passes.size(); ++i) {
    EXPECT_GT(passes[i]["intervals"].get<int>(),
              passes[i - 1]["intervals"].get<int>());
    EXPECT_LT(passes[i]["mesh_error"].get<double>(),
              passes[i - 1]["mesh_error"].get<double>());
  }
  // The result is the last pass: its grid and its error.
  EXPECT_EQ(passes.back()["knots"].get<std::vector<double>>(), r.tau);
  EXPECT_EQ(passes.back()["mesh_error"].get<double>(), r.mesh_error);
  EXPECT_EQ(r.intervals, passes.back()["intervals"].get<int>());
  // Refined where the error was: not every interval was split.
  EXPECT_LT(r.intervals, 10 << (passes.size() - 1));
  // The request stays the request.
  EXPECT_TRUE(r.spec.knots.empty());
  EXPECT_EQ(r.spec.intervals, 10);
}

// ph on the pseudospectral plugin: degrees raised (and intervals split)
// where the error is, every pass's degrees recorded, and the plugin's
// per-interval degrees reach the transcription. (The verdict is not
// asserted: on bryson-denham the degree-10 polynomials at the state
// constraint's junctions overshoot it between the points by 3.3e-6, which
// the harness measures as infeasible; see the README.)
TEST(Refine, PhRaisesDegreesWhereTheErrorIs) {
  RunSpec spec = Spec("bryson-denham", "orthogonal-collocation", 10);
  spec.refine = ParseRefine("strategy=ph");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_TRUE(r.refine->converged) << r.refine->stop;
  EXPECT_LE(r.mesh_error, 1e-7);
  EXPECT_EQ(r.status, SolveStatus::kSolved);
  const nlohmann::json& passes = r.refine->passes;
  ASSERT_GE(passes.size(), 2u);
  EXPECT_EQ(passes[0]["degrees"], std::vector<int>(10, 4));
  const std::vector<int> last = passes.back()["degrees"];
  EXPECT_EQ(static_cast<int>(last.size()), r.intervals);
  // Not uniform: some interval changed, another kept its degree 4.
  EXPECT_NE(*std::max_element(last.begin(), last.end()),
            *std::min_element(last.begin(), last.end()));
  // The NLP has the points of those degrees: 3 (x, v, u) per point, one
  // point per degree and interval (Radau), plus the final one.
  int points = 1;
  for (int p : last) points += p;
  EXPECT_EQ(r.nlp_dims.n, 3 * points);
}

// The violation between the points is refined too. ph on bryson-denham
// raises the junction intervals to degrees whose polynomials overshoot the
// state constraint between the points (2.8e-5 at N = 10, still 4.9e-6 in
// the second pass); bisected, the last pass is within the feasibility
// tolerance (1e-6) and the run feasible. Each pass records its violation.
TEST(Refine, BisectsWhereTheConstraintsFailBetweenThePoints) {
  RunSpec spec = Spec("bryson-denham", "orthogonal-collocation", 10);
  spec.refine = ParseRefine("strategy=ph");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_TRUE(r.refine->converged) << r.refine->stop;
  EXPECT_TRUE(r.metrics.feasible);
  const nlohmann::json& passes = r.refine->passes;
  ASSERT_GE(passes.size(), 2u);
  EXPECT_GT(passes[0]["violation"].get<double>(), 1e-6);
  EXPECT_LE(passes.back()["violation"].get<double>(),
            spec.metric_options.feasibility_tolerance);
  EXPECT_LE(r.metrics.path_violation,
            spec.metric_options.feasibility_tolerance);
}

// A violation that bisection does not shrink ends the run: on
// goddard-rocket, Hermite-Simpson's control interpolant overshoots the
// thrust bounds at a switch. With a loose tolerance (1e-4, met from the
// first pass, 8.7e-5) the violating intervals alone are bisected: the
// violation falls from 0.14 to 0.039 (N = 11), then rises to 0.041
// (N = 12), more than three quarters of the pass before, and the run stops
// as violation_between, not converged and infeasible.
TEST(Refine, StopsWhenTheViolationBetweenThePointsDoesNotFall) {
  RunSpec spec = Spec("goddard-rocket", "hermite-simpson", 10);
  spec.refine = ParseRefine("tolerance=1e-4");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_EQ(r.refine->stop, "violation_between");
  EXPECT_FALSE(r.refine->converged);
  EXPECT_FALSE(r.metrics.feasible);
  EXPECT_NE(r.verdict, Verdict::kSuccess);
  EXPECT_LE(r.mesh_error, 1e-4);
  const nlohmann::json& passes = r.refine->passes;
  ASSERT_GE(passes.size(), 3u);
  const size_t last = passes.size() - 1;
  const double before = passes[last - 1]["violation"].get<double>();
  const double after = passes[last]["violation"].get<double>();
  EXPECT_GT(after, 0.75 * before);
  EXPECT_GT(after, spec.metric_options.feasibility_tolerance);
  // Every pass before the last fell by a quarter or more.
  for (size_t i = 1; i < last; ++i) {
    EXPECT_LE(passes[i]["violation"].get<double>(),
              0.75 * passes[i - 1]["violation"].get<double>());
  }
  // Only the violating intervals were split: one more interval per pass.
  for (size_t i = 1; i < passes.size(); ++i) {
    EXPECT_EQ(passes[i]["intervals"].get<int>(),
              passes[i - 1]["intervals"].get<int>() + 1);
  }
  // Every later pass started from the previous one's multipliers.
  EXPECT_FALSE(passes[0]["warm_multipliers"].get<bool>());
  for (size_t i = 1; i < passes.size(); ++i) {
    EXPECT_TRUE(passes[i]["warm_multipliers"].get<bool>());
  }
}

TEST(Refine, PhNeedsPerIntervalDegrees) {
  RunSpec spec = Spec("bryson-denham", "hermite-simpson", 10);
  spec.refine = ParseRefine("strategy=ph");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSkipped);
  EXPECT_EQ(r.native_message,
            "transcription 'hermite-simpson' takes no per-interval degrees "
            "(option 'degrees'), which the ph refinement sets");
}

// ph may only set degrees the transcription declares (`degree`: 1 to 60).
TEST(Refine, PhDegreesOutsideTheTranscriptionsAreSkipped) {
  RunSpec spec = Spec("bryson-denham", "orthogonal-collocation", 10);
  spec.refine = ParseRefine("strategy=ph,max_degree=80");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kSkipped);
  EXPECT_EQ(r.native_message,
            "the ph refinement's degrees 3 to 80 are outside transcription "
            "'orthogonal-collocation''s 1 to 60 (option 'degree')");
}

// A first pass that fails (here the transcription refuses its degrees) ends
// the refinement with that pass's status and error.
TEST(Refine, AFailedFirstPassKeepsItsStatusAndError) {
  RunSpec spec = Spec("bryson-denham", "orthogonal-collocation", 10);
  AddOption("orthogonal-collocation.degrees=4,4", &spec);
  spec.refine = ParseRefine("strategy=ph");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  EXPECT_EQ(r.status, SolveStatus::kError);
  EXPECT_NE(r.error.find("option 'degrees' gives 2 degrees for a grid of 10 "
                         "intervals"),
            std::string::npos)
      << r.error;
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_EQ(r.refine->stop, "error");
  EXPECT_EQ(r.refine->passes.size(), 1u);
}

TEST(Refine, StopsAtMaxPassesAndSaysSo) {
  RunSpec spec = Spec("brachistochrone", "direct-transcription", 10);
  spec.refine = ParseRefine("max_passes=2");
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_FALSE(r.refine->converged);
  EXPECT_EQ(r.refine->stop, "max_passes");
  EXPECT_EQ(r.refine->passes.size(), 2u);
  EXPECT_GT(r.mesh_error, 1e-7);
}

TEST(Refine, AShootingMethodHasNoMeshErrorAndStopsAfterOnePass) {
  RunSpec spec = Spec("brachistochrone", "multiple-shooting", 10);
  spec.refine = RefineSettings{};
  const RunResult r = RunOne(testing::BuildRegistry(), spec);
  ASSERT_TRUE(r.refine.has_value());
  EXPECT_EQ(r.refine->stop, "not_collocation");
  EXPECT_EQ(r.refine->passes.size(), 1u);
  EXPECT_TRUE(std::isnan(r.mesh_error));
}

}  // namespace
}  // namespace trajbench::host
