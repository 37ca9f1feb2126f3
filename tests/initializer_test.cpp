// The OMPL initializers (issue 6) and the host's handling of initial
// guesses: determinism for a seed, dynamic consistency of ompl-control's
// guess, collision-free geometric guesses on the harness's dense grid, and
// a planning query that cannot be solved.
#include "trajbench/initializer.h"

#include <gtest/gtest.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/metrics.h"
#include "host/run.h"
#include "test_util.h"

namespace trajbench {
namespace {

using host::Registry;
using testing::BuildRegistry;

struct Guess {
  bool ok = false;
  std::string error;
  Trajectory trajectory;
  InitializerReport report;
};

Guess MakeGuess(const std::string& problem_name, const std::string& init,
                const host::OptionList& init_options, int intervals,
                const host::OptionList& params = {}) {
  const Registry& r = BuildRegistry();
  auto problem = Registry::Create<Problem>(
      r.Require(PluginKind::kProblem, problem_name), params);
  auto initializer = Registry::Create<Initializer>(
      r.Require(PluginKind::kInitializer, init), init_options);
  Guess g;
  g.ok = initializer->Initialize(*problem, Grid::Uniform(intervals),
                                 &g.trajectory, &g.report, &g.error);
  return g;
}

// The guess's states and controls, computed in a fresh child process, as
// every run of the harness is: OMPL's seed generator is per process.
std::vector<double> GuessInChild(const std::string& problem,
                                 const std::string& init,
                                 const host::OptionList& options,
                                 int intervals) {
  int fd[2];
  EXPECT_EQ(pipe(fd), 0);
  const pid_t pid = fork();
  if (pid == 0) {
    close(fd[0]);
    Guess g = MakeGuess(problem, init, options, intervals);
    std::vector<double> out = g.trajectory.x;
    out.insert(out.end(), g.trajectory.u.begin(), g.trajectory.u.end());
    if (!g.ok) out.clear();
    const size_t n = out.size();
    (void)!write(fd[1], &n, sizeof n);
    (void)!write(fd[1], out.data(), n * sizeof(double));
    close(fd[1]);
    _exit(0);
  }
  close(fd[1]);
  size_t n = 0;
  std::vector<double> out;
  if (read(fd[0], &n, sizeof n) == sizeof n) {
    out.resize(n);
    size_t got = 0;
    while (got < n * sizeof(double)) {
      ssize_t k = read(fd[0], reinterpret_cast<char*>(out.data()) + got,
                       n * sizeof(double) - got);
      if (k <= 0) break;
      got += k;
    }
  }
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  return out;
}

struct Case {
  std::string init;
  host::OptionList options;
};

class Determinism : public ::testing::TestWithParam<Case> {};

TEST_P(Determinism, SameSeedSameGuessOtherSeedOtherGuess) {
  const Case& c = GetParam();
  auto with_seed = [&](int seed) {
    host::OptionList o = c.options;
    o.emplace_back("seed", std::to_string(seed));
    return GuessInChild("point-mass-forest", c.init, o, 50);
  };
  const std::vector<double> a = with_seed(3), b = with_seed(3),
                            other = with_seed(4);
  ASSERT_FALSE(a.empty());
  EXPECT_EQ(a, b) << "seed 3 gave two different guesses";
  EXPECT_NE(a, other) << "seeds 3 and 4 gave the same guess";
}

// Budgets in iterations, with a time limit far away, so that the planners
// stop at the same point for a seed whatever the machine's load.
INSTANTIATE_TEST_SUITE_P(
    Ompl, Determinism,
    ::testing::Values(Case{"ompl-geometric", {{"time", "60"}}},
                      Case{"ompl-control",
                           {{"time", "60"}, {"iterations", "5000"}}}),
    [](const auto& info) {
      std::string n = info.param.init;
      for (char& ch : n)
        if (ch == '-') ch = '_';
      return n;
    });

// ompl-control's guess is one solution of the dynamics under its
// piecewise-constant controls, up to its RK4 integration (4 steps per grid
// interval): the harness's re-simulation of the guess (Dormand-Prince at
// 1e-10, the guess's zero-order-hold controls) reproduces its states to
// that accuracy. For the double integrator RK4 is exact (piecewise
// polynomial states), so what remains is the re-simulation's own error:
// Dormand-Prince at tolerance 1e-10 relative to states of order 10, over 50
// restarts, of order 1e-9. For the car, RK4's global error at step
// h/4 = 0.0625 s over 20 s is of order 1e-7 m.
TEST(OmplControl, GuessIsConsistentWithItsPropagation) {
  for (auto [problem, intervals, bound] :
       {std::tuple{"point-mass-forest", 50, 1e-7},
        std::tuple{"car-maze", 80, 1e-5}}) {
    SCOPED_TRACE(problem);
    Guess g = MakeGuess(problem, "ompl-control",
                        {{"iterations", "5000"}, {"time", "60"}}, intervals);
    ASSERT_TRUE(g.ok) << g.error;
    EXPECT_EQ(g.trajectory.control_interpolation,
              ControlInterpolation::kZeroOrderHold);
    auto p = Registry::Create<Problem>(
        BuildRegistry().Require(PluginKind::kProblem, problem), {});
    host::Metrics m = host::ComputeMetrics(*p, g.trajectory);
    ASSERT_TRUE(m.error.empty()) << m.error;
    EXPECT_LT(m.resim_error, bound);
    // And it avoids the obstacles, as its validity checker demands.
    EXPECT_GT(m.clearance_min, 0.0);
  }
}

// The obstacle problems, with the intervals their guesses are made on.
constexpr std::pair<const char*, int> kObstacleProblems[] = {
    {"point-mass-forest", 50}, {"car-maze", 80}, {"arm-obstacle", 50}};

// A geometric guess is collision-free on the harness's dense grid (20
// points per interval), against the true obstacles, for every obstacle
// problem; it starts and ends at rest where the problem does.
TEST(OmplGeometric, GuessIsCollisionFreeOnTheDenseGrid) {
  for (auto [problem, intervals] : kObstacleProblems) {
    SCOPED_TRACE(problem);
    Guess g = MakeGuess(problem, "ompl-geometric", {}, intervals);
    ASSERT_TRUE(g.ok) << g.error;
    auto p = Registry::Create<Problem>(
        BuildRegistry().Require(PluginKind::kProblem, problem), {});
    host::Metrics m = host::ComputeMetrics(*p, g.trajectory);
    EXPECT_GT(m.clearance_min, 0.0);
    EXPECT_LE(m.path_violation, 0.0);
  }
}

// The straight line of each obstacle problem is blocked: that is their
// point.
TEST(ObstacleProblems, StraightLineCollides) {
  for (auto [problem, intervals] : kObstacleProblems) {
    SCOPED_TRACE(problem);
    Guess g = MakeGuess(problem, "linear", {}, intervals);
    ASSERT_TRUE(g.ok) << g.error;
    auto p = Registry::Create<Problem>(
        BuildRegistry().Require(PluginKind::kProblem, problem), {});
    EXPECT_LT(host::ComputeMetrics(*p, g.trajectory).clearance_min, 0.0);
  }
}

// A goal inside a disc: both planners refuse the query with the reason, and
// the harness records an initializer failure (or, when asked, solves from
// the default guess and says so), not a crash.
TEST(Ompl, UnsolvableQueryIsAnInitializerFailure) {
  const host::OptionList inside = {{"goal_x", "5"}, {"goal_y", "5"}};
  for (const char* init : {"ompl-geometric", "ompl-control"}) {
    SCOPED_TRACE(init);
    Guess g = MakeGuess("point-mass-forest", init, {}, 50, inside);
    EXPECT_FALSE(g.ok);
    EXPECT_NE(g.error.find("goal"), std::string::npos) << g.error;
    EXPECT_NE(g.error.find("is in collision"), std::string::npos) << g.error;

    host::RunSpec spec;
    spec.problem.name = "point-mass-forest";
    spec.transcription.name = "hermite-simpson";
    spec.solver.name = "ipopt";
    spec.initializer.name = init;
    spec.intervals = 20;
    spec.problem.options = {{"goal_x", "5"}, {"goal_y", "5"}};
    spec.settings.max_iterations = 5;
    host::RunResult r = host::RunOne(BuildRegistry(), spec);
    EXPECT_EQ(r.status, SolveStatus::kError);
    EXPECT_EQ(r.init_status, "failed");
    EXPECT_NE(r.error.find("initializer '" + std::string(init) +
                           "' failed: the goal"),
              std::string::npos)
        << r.error;

    spec.init_fallback = true;
    r = host::RunOne(BuildRegistry(), spec);
    EXPECT_EQ(r.init_status, "fallback");
    EXPECT_NE(r.status, SolveStatus::kError) << r.error;
    EXPECT_NE(r.init_error.find("is in collision"), std::string::npos);
  }
}

TEST(Ompl, ProblemWithoutPlanningViewIsAClearFailure) {
  Guess g = MakeGuess("cartpole", "ompl-geometric", {}, 20);
  EXPECT_FALSE(g.ok);
  EXPECT_EQ(g.error,
            "problem 'cartpole' has no planning view "
            "(ProblemInfo::planning), which ompl-geometric needs");
}

// The figures an OMPL initializer reports reach the run's JSON with the
// harness's own metrics of the guess.
// The warm start: a stored trajectory sampled at the grid's knots. Its
// samples are exact for data linear in time, on any grid; the stored
// horizon is stretched onto a fixed one and kept for a free final time.

// Writes a `solve --json --trajectory`-shaped file: states (x, v) and the
// control u linear in time on the knots `t`.
std::string WriteRun(const std::string& name, const std::vector<double>& t,
                     const std::vector<std::string>& states = {"x", "v"}) {
  nlohmann::json traj = {
      {"t", t}, {"state_names", states}, {"control_names", {"u"}}};
  std::vector<double> x, u;
  for (double ti : t) {
    x.push_back(1 + 2 * ti);
    x.push_back(-3 * ti);
    u.push_back(0.5 - ti);
  }
  traj["x"] = x;
  traj["u"] = u;
  traj["nx"] = 2;
  traj["nu"] = 1;
  const std::string path = ::testing::TempDir() + "/" + name + ".json";
  std::ofstream(path) << nlohmann::json{
      {"problem", "double-integrator"},
      {"trajectory", traj}}.dump();
  return path;
}

TEST(WarmStart, SamplesLinearDataExactlyOnAnyGrid) {
  const std::string path = WriteRun("linear", {0, 0.1, 0.35, 0.6, 1});
  Guess g = MakeGuess("double-integrator", "warm-start", {{"file", path}}, 7);
  ASSERT_TRUE(g.ok) << g.error;
  ASSERT_EQ(g.trajectory.t.size(), 8u);
  EXPECT_DOUBLE_EQ(g.trajectory.t.back(), 1.0);
  for (size_t j = 0; j < g.trajectory.t.size(); ++j) {
    const double t = g.trajectory.t[j];
    EXPECT_NEAR(g.trajectory.x[2 * j], 1 + 2 * t, 1e-14) << "knot " << j;
    EXPECT_NEAR(g.trajectory.x[2 * j + 1], -3 * t, 1e-14) << "knot " << j;
    EXPECT_NEAR(g.trajectory.u[j], 0.5 - t, 1e-14) << "knot " << j;
  }
  bool noted = false;
  for (const auto& [name, value] : g.report.notes) {
    noted |= name == "source" && value == path;
  }
  EXPECT_TRUE(noted);
}

TEST(WarmStart, StretchesTheStoredHorizonOntoAFixedOne) {
  // Stored on [0, 2]; the problem's horizon is [0, 1]: the guess at t is
  // the stored trajectory at 2 t.
  const std::string path = WriteRun("stretch", {0, 0.5, 2});
  Guess g = MakeGuess("double-integrator", "warm-start", {{"file", path}}, 4);
  ASSERT_TRUE(g.ok) << g.error;
  for (size_t j = 0; j < g.trajectory.t.size(); ++j) {
    const double s = 2 * g.trajectory.t[j];
    EXPECT_NEAR(g.trajectory.x[2 * j], 1 + 2 * s, 1e-14);
    EXPECT_NEAR(g.trajectory.u[j], 0.5 - s, 1e-14);
  }
}

TEST(WarmStart, KeepsTheStoredFinalTimeOfAFreeFinalTime) {
  const std::string path = WriteRun("free", {0, 1.2, 3.7});
  Guess g =
      MakeGuess("double-integrator-mintime", "warm-start", {{"file", path}}, 5);
  ASSERT_TRUE(g.ok) << g.error;
  EXPECT_DOUBLE_EQ(g.trajectory.t.back(), 3.7);
  EXPECT_NEAR(g.trajectory.x[2 * 5], 1 + 2 * 3.7, 1e-13);
}

TEST(WarmStart, ErrorsNameTheSourceAndWhatIsWrong) {
  const std::string other = WriteRun("other", {0, 1}, {"p", "q"});
  Guess g = MakeGuess("double-integrator", "warm-start", {{"file", other}}, 4);
  EXPECT_FALSE(g.ok);
  EXPECT_EQ(g.error, "warm-start: " + other +
                         ": its states (p, q) and controls (u) are not the "
                         "problem's (x, v; u)");
  g = MakeGuess("double-integrator", "warm-start",
                {{"file", "/nonexistent/run.json"}}, 4);
  EXPECT_EQ(g.error, "warm-start: /nonexistent/run.json: cannot be read");
  const std::string bare = ::testing::TempDir() + "/bare.json";
  std::ofstream(bare) << R"({"problem": "double-integrator"})";
  g = MakeGuess("double-integrator", "warm-start", {{"file", bare}}, 4);
  EXPECT_EQ(g.error, "warm-start: " + bare +
                         ": holds no trajectory (write it with `trajbench "
                         "solve --json --trajectory`)");
  try {
    MakeGuess("double-integrator", "warm-start", {}, 4);
    ADD_FAILURE() << "no source accepted";
  } catch (const std::exception& e) {
    EXPECT_NE(std::string(e.what()).find(
                  "warm-start: give either file, or db with run_key, as the "
                  "source of the trajectory"),
              std::string::npos)
        << e.what();
  }
}

TEST(WarmStart, ReadsARunOfAResultsDatabase) {
  const std::string db = ::testing::TempDir() + "/warm.db";
  std::remove(db.c_str());
  sqlite3* h = nullptr;
  ASSERT_EQ(sqlite3_open(db.c_str(), &h), SQLITE_OK);
  const char* sql =
      "CREATE TABLE runs (run_key TEXT PRIMARY KEY, problem TEXT);"
      "CREATE TABLE trajectories (run_key TEXT PRIMARY KEY, nx INTEGER, nu "
      "INTEGER, t TEXT, x TEXT, u TEXT, state_names TEXT, control_names "
      "TEXT);"
      "INSERT INTO runs VALUES ('00000000000000aa', 'double-integrator');"
      "INSERT INTO trajectories VALUES ('00000000000000aa', 2, 1, '[0, 1]', "
      "'[1, 0, 3, -3]', '[0.5, -0.5]', '[\"x\", \"v\"]', '[\"u\"]');";
  ASSERT_EQ(sqlite3_exec(h, sql, nullptr, nullptr, nullptr), SQLITE_OK);
  sqlite3_close(h);
  Guess g = MakeGuess("double-integrator", "warm-start",
                      {{"db", db}, {"run_key", "00000000000000aa"}}, 4);
  ASSERT_TRUE(g.ok) << g.error;
  EXPECT_NEAR(g.trajectory.x[2 * 2], 2.0, 1e-14);  // t = 0.5.
  EXPECT_NEAR(g.trajectory.u[2], 0.0, 1e-14);
  g = MakeGuess("double-integrator", "warm-start",
                {{"db", db}, {"run_key", "ffffffffffffffff"}}, 4);
  EXPECT_EQ(g.error, "warm-start: " + db +
                         " (run ffffffffffffffff): no stored trajectory of "
                         "this run (a run of `trajbench run "
                         "--no-trajectories`, or a key not in the database)");
}

TEST(Ompl, RunRecordsPlanningFiguresAndGuessMetrics) {
  host::RunSpec spec;
  spec.problem.name = "point-mass-forest";
  spec.transcription.name = "hermite-simpson";
  spec.solver.name = "ipopt";
  spec.initializer.name = "ompl-geometric";
  spec.intervals = 30;
  spec.settings.max_iterations = 3;
  host::RunResult r = host::RunOne(BuildRegistry(), spec);
  const host::RunRecord d = host::MakeRecord(r);
  EXPECT_EQ(d.Text(host::Field::init_status), "ok");
  const nlohmann::json& report = d[host::Field::init_report];
  EXPECT_GE(report.at("planning_time_s").get<double>(), 0.0);
  EXPECT_EQ(report.at("exact").get<double>(), 1.0);
  EXPECT_EQ(report.at("seed").get<double>(), 0.0);
  EXPECT_GT(d.Real(host::Field::guess_clearance_min), 0.0);
}

}  // namespace
}  // namespace trajbench
