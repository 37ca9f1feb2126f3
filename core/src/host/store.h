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

#include "host/loader.h"
#include "host/record.h"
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

enum class StoreMode {
  // Creates the database and its schema if needed (run, merge's output).
  kReadWrite,
  // Reads an existing trajbench database and writes nothing to it (report,
  // compare, merge's inputs).
  kReadOnly,
};

class Store {
 public:
  // Opens the database at `path`, a file path (SQLite URIs and ":memory:"
  // are refused: results must persist). kReadOnly refuses, with a
  // UsageError naming the file, a path that does not exist, a file that is
  // not an SQLite database and a database without trajbench's tables;
  // every mode refuses another schema version. Other failures are
  // StoreError.
  explicit Store(const std::string& path,
                 StoreMode mode = StoreMode::kReadWrite);
  ~Store();
  Store(const Store&) = delete;
  Store& operator=(const Store&) = delete;

  int64_t BeginExperiment(const ExperimentInfo& info);
  // state: running, completed, interrupted, failed.
  void EndExperiment(int64_t id, const std::string& state);

  // Keys of every recorded run, but for workers that a stop signal ended
  // (crashed by SIGHUP, SIGINT or SIGTERM): --resume runs those again.
  std::set<std::string> RecordedKeys();
  // Writes the record (its fields as the runs table's columns, with
  // experiment_id, host and finished set here), its iteration history and
  // its trajectory (if it has one) in one transaction; replaces an earlier
  // row of its run_key.
  void RecordRun(int64_t experiment, RunRecord record);

  // Copies every experiment and run of another database into this one.
  // A run key present in both is an error unless the rows are identical
  // (every column but experiment_id). Throws StoreError naming the keys.
  // The input is checked first (a trajbench database of this schema that
  // passes SQLite's integrity check: CheckIntegrity). Returns how many of
  // its runs are cells already present from another build (same problem
  // label, grid, method, seed and repetition, another `build`): kept
  // apart under their own keys.
  int64_t Merge(const std::string& other);

  // Throws StoreError unless SQLite's quick_check passes.
  void CheckIntegrity();

  sqlite3* db() { return db_; }
  void Exec(const std::string& sql);

 private:
  // Ends an open transaction, if SQLite has not ended it itself.
  void Rollback();

  sqlite3* db_ = nullptr;
  std::string path_;
};

// One writer per database: an exclusive flock(2) on DB.lock, held while the
// object lives (`run` and `merge` take it for their output; readers do
// not). The file holds the holder's pid and is removed on release; a holder
// killed with SIGKILL leaves the file but not the lock.
class WriterLock {
 public:
  // Throws StoreError naming the database and the pid that holds it.
  explicit WriterLock(const std::string& db);
  ~WriterLock();
  WriterLock(const WriterLock&) = delete;
  WriterLock& operator=(const WriterLock&) = delete;

  // The lock file also holds kReserveBytes of the database's filesystem
  // (written when the lock is taken, where there is room), so that a run
  // stopped by a full disk can still mark its experiment failed: this
  // frees them. Idempotent.
  void ReleaseReserve();
  static constexpr size_t kReserveBytes = 64 * 1024;

 private:
  std::string path_;
  int fd_ = -1;
  off_t pid_bytes_ = 0;
};

// The runs table as records (JSON columns parsed back), in the order of
// problem, label, N, method, seed and repetition.
std::vector<RunRecord> ReadRuns(Store& store, const std::string& where = "");
std::vector<nlohmann::json> Query(Store& store, const std::string& sql);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_STORE_H_
