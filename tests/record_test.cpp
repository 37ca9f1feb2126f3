// The run record (host/record.h): its table, its types, and that the JSON
// and the store give back what went in.
#include "host/record.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <limits>
#include <set>

#include "host/store.h"

namespace trajbench::host {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(RunRecord, EveryFieldHasOneNameATypeAUnitAndAMeaning) {
  std::set<std::string> names;
  for (size_t i = 0; i < RunFields().size(); ++i) {
    const FieldSpec& f = RunFields()[i];
    EXPECT_EQ(static_cast<size_t>(f.field), i) << f.name;
    EXPECT_TRUE(names.insert(f.name).second) << "twice: " << f.name;
    EXPECT_NE(std::string(f.unit), "") << f.name;
    EXPECT_GT(std::string(f.meaning).size(), 5u) << f.name;
    ASSERT_TRUE(FindField(f.name).has_value()) << f.name;
    EXPECT_EQ(*FindField(f.name), f.field);
  }
  EXPECT_FALSE(FindField("dense_defect").has_value());
  EXPECT_EQ(RunFields().front().field, Field::run_key);
}

TEST(RunRecord, SetRefusesAValueOfAnotherTypeNamingTheField) {
  RunRecord r;
  try {
    r.Set(Field::objective, "fast");
    FAIL() << "a text in a real field";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'objective' (real)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(r.Set(Field::status, 3), std::invalid_argument);
  EXPECT_THROW(r.Set(Field::iterations, 2.5), std::invalid_argument);
  EXPECT_THROW(r.Set(Field::iterations, true), std::invalid_argument);
  EXPECT_THROW(r.Set(Field::feasible, 2), std::invalid_argument);
  // What is accepted, and how it is held.
  r.Set(Field::iterations, 3.0);
  EXPECT_TRUE(r[Field::iterations].is_number_integer());
  r.Set(Field::feasible, 1);
  EXPECT_TRUE(r[Field::feasible].is_boolean());
  EXPECT_TRUE(r.Flag(Field::feasible));
  r.Set(Field::objective, NAN);
  EXPECT_TRUE(r[Field::objective].is_null());
  EXPECT_TRUE(std::isnan(r.Real(Field::objective)));
  r.Set(Field::objective, "-inf");
  EXPECT_EQ(r.Real(Field::objective), -kInf);
}

RunRecord Sample() {
  RunRecord r;
  r.Set(Field::run_key, "00000000000000aa");
  r.Set(Field::problem, "cartpole");
  r.Set(Field::problem_params, {{"mass", "1.5"}});
  r.Set(Field::knots, {0.0, 0.25, 1.0});
  r.Set(Field::intervals, 2);
  r.Set(Field::status, "solved");
  r.Set(Field::verdict, "success");
  r.Set(Field::success, true);
  r.Set(Field::feasible, true);
  r.Set(Field::objective, 58.80764217);
  r.Set(Field::clearance_min, kInf);
  r.Set(Field::objective_gap, NAN);
  r.Set(Field::iterations, 17);
  r.Set(Field::solve_time, 0.033);
  r.history = {{0, 1.0, 0.5, 0.25, 0.1, 0.0, 0.0, 0.0},
               {1, 0.5, NAN, 0.125, 0.01, 1.0, kInf, 1e-4}};
  r.trajectory = {{"nx", 1},
                  {"nu", 1},
                  {"t", {0.0, 1.0}},
                  {"x", {0.0, 1.0}},
                  {"u", {2.0, 3.0}},
                  {"state_names", {"q"}},
                  {"control_names", {"f"}}};
  return r;
}

void ExpectSameFields(const RunRecord& a, const RunRecord& b,
                      std::initializer_list<Field> skip = {}) {
  for (const FieldSpec& f : RunFields()) {
    bool skipped = false;
    for (Field s : skip) skipped |= s == f.field;
    if (skipped) continue;
    EXPECT_EQ(a[f.field], b[f.field]) << f.name;
  }
}

void ExpectSameHistory(const RunRecord& a, const RunRecord& b) {
  ASSERT_EQ(a.history.size(), b.history.size());
  auto same = [](double x, double y) {
    return (std::isnan(x) && std::isnan(y)) || x == y;
  };
  for (size_t i = 0; i < a.history.size(); ++i) {
    const IterationRecord &x = a.history[i], &y = b.history[i];
    EXPECT_EQ(x.iteration, y.iteration);
    EXPECT_TRUE(same(x.objective, y.objective) &&
                same(x.primal_infeasibility, y.primal_infeasibility) &&
                same(x.dual_infeasibility, y.dual_infeasibility) &&
                same(x.mu, y.mu) && same(x.primal_step, y.primal_step) &&
                same(x.dual_step, y.dual_step) &&
                same(x.regularization, y.regularization))
        << "row " << i;
  }
}

// One spelling of the reals JSON cannot hold, both ways.
TEST(RunRecord, RealsThatJsonCannotHold) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_EQ(RealToJson(inf), "inf");
  EXPECT_EQ(RealToJson(-inf), "-inf");
  EXPECT_TRUE(RealToJson(std::nan("")).is_null());
  EXPECT_EQ(RealToJson(2.5), 2.5);
  EXPECT_EQ(RealFromJson("inf"), inf);
  EXPECT_EQ(RealFromJson("-inf"), -inf);
  EXPECT_EQ(RealFromJson(3), 3.0);
  EXPECT_TRUE(std::isnan(RealFromJson(nullptr)));
  EXPECT_TRUE(std::isnan(RealFromJson("infinity")));
}

TEST(RunRecord, JsonGivesBackEveryFieldInfinitiesIncluded) {
  const RunRecord r = Sample();
  const nlohmann::json j =
      RecordToJson(r, {FieldOrigin::kSpec, FieldOrigin::kCell,
                       FieldOrigin::kRun, FieldOrigin::kProcess});
  EXPECT_EQ(j["clearance_min"], "inf");
  EXPECT_TRUE(j["objective_gap"].is_null());
  EXPECT_EQ(j.size(), RunFields().size() + 3);  // history_columns, history,
                                                // trajectory
  const RunRecord back = RecordFromJson(nlohmann::json::parse(j.dump()));
  ExpectSameFields(r, back);
  ExpectSameHistory(r, back);
  EXPECT_EQ(back.trajectory, r.trajectory);
  // Only the origins asked for.
  const nlohmann::json run = FieldsToJson(r, {FieldOrigin::kRun});
  EXPECT_FALSE(run.contains("run_key"));
  EXPECT_FALSE(run.contains("problem"));
  EXPECT_TRUE(run.contains("objective"));
  // A value that does not fit its field is refused, naming it.
  EXPECT_THROW(RecordFromJson({{"iterations", "many"}}), std::invalid_argument);
}

TEST(RunRecord, TheStoreGivesBackWhatItWasGiven) {
  const std::string db =
      (std::filesystem::temp_directory_path() /
       ("trajbench_record_test_" + std::to_string(getpid()) + ".db"))
          .string();
  std::filesystem::remove(db);
  {
    Store store(db);
    store.RecordRun(7, Sample());
  }
  Store store(db, StoreMode::kReadOnly);
  std::vector<RunRecord> runs = ReadRuns(store);
  ASSERT_EQ(runs.size(), 1u);
  const RunRecord& back = runs[0];
  // The store sets these three itself.
  ExpectSameFields(Sample(), back,
                   {Field::experiment_id, Field::host, Field::finished});
  EXPECT_EQ(back[Field::experiment_id], 7);
  EXPECT_FALSE(back.Text(Field::finished).empty());
  // The history and the trajectory are tables of their own.
  auto h = Query(store, "SELECT * FROM iterations ORDER BY step");
  ASSERT_EQ(h.size(), 2u);
  EXPECT_TRUE(h[1]["primal_infeasibility"].is_null());
  EXPECT_EQ(h[1]["dual_step"], "inf");
  auto t = Query(store, "SELECT * FROM trajectories");
  ASSERT_EQ(t.size(), 1u);
  EXPECT_EQ(t[0]["u"], "[2.0,3.0]");
  std::filesystem::remove(db);
  std::filesystem::remove(db + "-wal");
  std::filesystem::remove(db + "-shm");
}

}  // namespace
}  // namespace trajbench::host
