// The results store: one SQLite database (WAL mode), schema in
// results/SCHEMA.md. Every run is written in its own transaction the moment
// it ends, so a runner killed at any moment leaves every finished run.
#ifndef TRAJBENCH_HOST_STORE_H_
#define TRAJBENCH_HOST_STORE_H_

#include <cstdint>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "host/suite.h"
#include "host/worker.h"

struct sqlite3;

namespace trajbench::host {

class StoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ExperimentInfo {
  const Suite* suite = nullptr;
  int jobs = 1;
  std::string shard;   // "K/N" or empty.
  std::string filter;  // The --filter expression, or empty.
  bool resume = false;
  std::string command;     // The command line.
  nlohmann::json plugins;  // [{kind, name, version, backend_version, path}].
};

// One column of the runs table.
struct RunColumn {
  const char* name;
  const char* type;  // SQLite type: TEXT, INTEGER, REAL.
};
const std::vector<RunColumn>& RunColumns();

class Store {
 public:
  // Opens (creating if needed) the database and its schema. Throws
  // StoreError.
  explicit Store(const std::string& path);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int64_t BeginExperiment(const ExperimentInfo& info);
  // state: running, completed, interrupted, failed.
  void EndExperiment(int64_t id, const std::string& state);

  // Keys of every recorded run.
  std::set<std::string> RecordedKeys();
  // Writes the run, its iteration history and its trajectory (if the
  // result has one) in one transaction; replaces an earlier row of the key.
  void RecordRun(int64_t experiment, const Outcome& outcome, int jobs);

  // Copies every experiment and run of another database into this one.
  // A run key present in both is an error unless the rows are identical
  // (every column but experiment_id). Throws StoreError naming the keys.
  void Merge(const std::string& other);

  sqlite3* db() { return db_; }
  void Exec(const std::string& sql);

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
};

// The runs table as rows of column name -> value (null, number or text).
std::vector<nlohmann::json> ReadRuns(Store& store,
                                     const std::string& where = "");
std::vector<nlohmann::json> Query(Store& store, const std::string& sql);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_STORE_H_
