#include "host/store.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <fmt/ranges.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <functional>
#include <limits>
#include <tuple>

#include "host/provenance.h"
#include "host/verdict.h"

namespace trajbench::host {
namespace {

// Bumped when the schema changes; a database of another version is refused.
constexpr int kSchemaVersion = 10;

const char* kSchema = R"SQL(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT);
CREATE TABLE IF NOT EXISTS experiments (
  id INTEGER PRIMARY KEY,
  suite_name TEXT, suite_path TEXT, suite_hash TEXT, suite_text TEXT,
  host TEXT, cpu TEXT, cores INTEGER, compiler TEXT, build_tag TEXT,
  git_revision TEXT, trajbench_version TEXT, plugins TEXT,
  jobs INTEGER, shard TEXT, filter TEXT, resume INTEGER, command TEXT,
  cells INTEGER, started TEXT, ended TEXT, state TEXT);
CREATE TABLE IF NOT EXISTS iterations (
  run_key TEXT, step INTEGER, iteration INTEGER, objective REAL,
  primal_infeasibility REAL, dual_infeasibility REAL, mu REAL,
  primal_step REAL, dual_step REAL, regularization REAL,
  PRIMARY KEY (run_key, step));
CREATE TABLE IF NOT EXISTS trajectories (
  run_key TEXT PRIMARY KEY, nx INTEGER, nu INTEGER,
  t TEXT JSON, x TEXT JSON, u TEXT JSON, state_names TEXT JSON,
  control_names TEXT JSON, bounds TEXT JSON, dense_t TEXT JSON,
  dense_x TEXT JSON, dense_u TEXT JSON, analytic_x TEXT JSON,
  analytic_u TEXT JSON);
)SQL";

std::string Now() {
  std::time_t now = std::time(nullptr);
  char stamp[64];
  std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
  return stamp;
}

// SQLite's message with the database file and, for a failed write, what
// the system says: the reason if SQLite kept one, the space left on the
// file system and a file-size limit (RLIMIT_FSIZE) if there is one.
std::string Failure(sqlite3* db) {
  const char* name = sqlite3_db_filename(db, "main");
  const std::string file = name && *name ? name : "(database)";
  std::string m = fmt::format("{}: {}", file, sqlite3_errmsg(db));
  const int code = sqlite3_errcode(db);
  if (code != SQLITE_IOERR && code != SQLITE_FULL && code != SQLITE_CANTOPEN) {
    return m;
  }
  std::vector<std::string> why;
  if (const int e = sqlite3_system_errno(db); e != 0) {
    why.push_back(std::strerror(e));
  }
  const std::string dir = std::filesystem::path(file).parent_path().string();
  struct statvfs fs {};
  if (!dir.empty() && statvfs(dir.c_str(), &fs) == 0) {
    why.push_back(fmt::format(
        "{} bytes free in {}",
        static_cast<unsigned long long>(fs.f_bavail) * fs.f_frsize, dir));
  }
  rlimit limit{};
  if (getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY) {
    why.push_back(fmt::format("file-size limit {} bytes",
                              static_cast<unsigned long long>(limit.rlim_cur)));
  }
  if (!why.empty()) m += " (" + fmt::format("{}", fmt::join(why, "; ")) + ")";
  return m;
}

class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &s_, nullptr) != SQLITE_OK) {
      throw StoreError(
          fmt::format("{} in: {}", Failure(db), sql.substr(0, 200)));
    }
  }
  ~Statement() { sqlite3_finalize(s_); }
  void Bind(int i, const nlohmann::json& v) {
    if (v.is_null()) {
      sqlite3_bind_null(s_, i);
    } else if (v.is_boolean()) {
      sqlite3_bind_int64(s_, i, v.get<bool>() ? 1 : 0);
    } else if (v.is_number_integer()) {
      sqlite3_bind_int64(s_, i, v.get<int64_t>());
    } else if (v.is_number()) {
      sqlite3_bind_double(s_, i, v.get<double>());
    } else if (v.is_string()) {
      const std::string& s = v.get_ref<const std::string&>();
      sqlite3_bind_text(s_, i, s.c_str(), static_cast<int>(s.size()),
                        SQLITE_TRANSIENT);
    } else {
      std::string s = v.dump();
      sqlite3_bind_text(s_, i, s.c_str(), static_cast<int>(s.size()),
                        SQLITE_TRANSIENT);
    }
  }
  bool Step(sqlite3* db) {
    int rc = sqlite3_step(s_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StoreError(Failure(db));
  }
  nlohmann::json Column(int i) {
    switch (sqlite3_column_type(s_, i)) {
      case SQLITE_INTEGER:
        return sqlite3_column_int64(s_, i);
      case SQLITE_FLOAT: {
        // SQLite holds no NaN (it stores NULL).
        return RealToJson(sqlite3_column_double(s_, i));
      }
      case SQLITE_TEXT:
        return std::string(
            reinterpret_cast<const char*>(sqlite3_column_text(s_, i)));
      default:
        return nullptr;
    }
  }
  sqlite3_stmt* get() { return s_; }

 private:
  sqlite3_stmt* s_ = nullptr;
};

// The SQL type of a field's column; the key is the first field.
std::string ColumnType(const FieldSpec& f) {
  std::string type = FieldSqlType(f.type);
  if (f.field == Field::run_key) type += " PRIMARY KEY";
  return type;
}

// A field's value as its column holds it: JSON compact as text.
nlohmann::json ColumnValue(const FieldSpec& f, const nlohmann::json& v) {
  if (f.type == FieldType::kJson && !v.is_null()) return v.dump();
  return v;
}

}  // namespace

Store::Store(const std::string& path, StoreMode mode) : path_(path) {
  // SQLite would read these as an in-memory or URI database: nothing would
  // be kept, or not where the user thinks.
  if (path.empty() || path == ":memory:" || path.rfind("file:", 0) == 0) {
    throw UsageError(fmt::format(
        "database '{}': give a file path (SQLite URIs and in-memory "
        "databases keep nothing)",
        path));
  }
  const bool read_only = mode == StoreMode::kReadOnly;
  if (read_only && access(path.c_str(), F_OK) != 0) {
    throw UsageError(fmt::format("no such database '{}'", path));
  }
  const int flags = read_only ? SQLITE_OPEN_READONLY
                              : SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE;
  if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw StoreError(fmt::format("cannot open database '{}': {}", path, msg));
  }
  sqlite3_busy_timeout(db_, 10000);
  try {
    if (read_only) {
      // Reading the catalog fails on a file that is not a database.
      std::vector<nlohmann::json> tables;
      try {
        tables = Query(*this,
                       "SELECT name FROM sqlite_master WHERE type = 'table' "
                       "AND name IN ('meta', 'runs', 'experiments')");
      } catch (const StoreError& e) {
        throw UsageError(fmt::format(
            "'{}' is not a trajbench results database ({})", path, e.what()));
      }
      if (tables.size() != 3) {
        throw UsageError(fmt::format(
            "'{}' is not a trajbench results database (no meta, runs and "
            "experiments tables)",
            path));
      }
    } else {
      Exec("PRAGMA journal_mode=WAL");
      // NORMAL in WAL mode: a committed run survives the process being
      // killed (only a power loss can lose the last transactions).
      Exec("PRAGMA synchronous=NORMAL");
      Exec(kSchema);
      std::string cols;
      for (const FieldSpec& f : RunFields()) {
        cols += fmt::format("{}{} {}", cols.empty() ? "" : ", ", f.name,
                            ColumnType(f));
      }
      Exec("CREATE TABLE IF NOT EXISTS runs (" + cols + ")");
    }
    auto v =
        Query(*this, "SELECT value FROM meta WHERE key = 'schema_version'");
    if (v.empty() && !read_only) {
      Exec(fmt::format("INSERT INTO meta VALUES ('schema_version', '{}')",
                       kSchemaVersion));
    } else if (v.empty() || v[0]["value"] != std::to_string(kSchemaVersion)) {
      throw StoreError(fmt::format(
          "database '{}' has schema version {}, this trajbench reads and "
          "writes {}",
          path, v.empty() ? "none" : v[0]["value"].dump(), kSchemaVersion));
    }
  } catch (...) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw;
  }
}

void Store::CheckIntegrity() {
  std::vector<nlohmann::json> r = Query(*this, "PRAGMA quick_check");
  if (r.size() != 1 || r[0].begin().value() != "ok") {
    throw StoreError(fmt::format(
        "database '{}' fails SQLite's integrity "
        "check: {}",
        path_, r.empty() ? "no answer" : r[0].begin().value().dump()));
  }
}

WriterLock::WriterLock(const std::string& db) : path_(db + ".lock") {
  while (true) {
    fd_ = open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) {
      throw StoreError(fmt::format("{}: cannot create the lock file {}: {}", db,
                                   path_, std::strerror(errno)));
    }
    if (flock(fd_, LOCK_EX | LOCK_NB) != 0) {
      const int e = errno;
      char pid[32] = {0};
      const ssize_t n = pread(fd_, pid, sizeof pid - 1, 0);
      close(fd_);
      fd_ = -1;
      if (e == EWOULDBLOCK) {
        // The pid's line, before the reserve's zeros.
        std::string holder(pid, n > 0 ? static_cast<size_t>(n) : 0);
        holder = holder.substr(0, holder.find_first_of(std::string("\n\0", 2)));
        throw StoreError(fmt::format(
            "{}: another trajbench process (pid {}) is writing to this "
            "database (lock {}); wait for it to end, or use another --db",
            db, holder.empty() ? "unknown" : holder, path_));
      }
      throw StoreError(
          fmt::format("{}: cannot lock {}: {}", db, path_, std::strerror(e)));
    }
    // The file may have been removed by its last holder between open and
    // flock: then the lock is on a file nobody else can find. Retry.
    struct stat held {
    }, named{};
    if (fstat(fd_, &held) == 0 && stat(path_.c_str(), &named) == 0 &&
        held.st_ino == named.st_ino && held.st_dev == named.st_dev) {
      break;
    }
    close(fd_);
  }
  const std::string pid = std::to_string(getpid()) + "\n";
  if (ftruncate(fd_, 0) != 0 || pwrite(fd_, pid.data(), pid.size(), 0) !=
                                    static_cast<ssize_t>(pid.size())) {
    // The pid is for the message only; the lock holds without it.
  }
  pid_bytes_ = static_cast<off_t>(pid.size());
  // The reserve: real blocks (zeros written, not a hole), so that freeing
  // them gives SQLite room for the journal and the pages of one UPDATE.
  // Where there is no room for it, the run goes on without one.
  const std::vector<char> zeros(kReserveBytes, 0);
  if (pwrite(fd_, zeros.data(), zeros.size(), pid_bytes_) !=
          static_cast<ssize_t>(zeros.size()) ||
      fdatasync(fd_) != 0) {
    ReleaseReserve();
  }
}

void WriterLock::ReleaseReserve() {
  if (fd_ >= 0 && ftruncate(fd_, pid_bytes_) != 0) {
    // Nothing more to free.
  }
}

WriterLock::~WriterLock() {
  if (fd_ < 0) return;
  unlink(path_.c_str());  // While held: nobody can lock this inode after.
  close(fd_);
}

Store::~Store() {
  if (db_ != nullptr) sqlite3_close(db_);
}

void Store::Rollback() {
  // SQLite may have rolled back already (a full disk, SQLITE_FULL): then
  // there is nothing to undo, and the first error is the one to report.
  if (sqlite3_get_autocommit(db_) == 0) {
    sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
  }
}

void Store::Exec(const std::string& sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
    sqlite3_free(err);
    throw StoreError(Failure(db_));
  }
}

std::vector<nlohmann::json> Query(Store& store, const std::string& sql) {
  Statement s(store.db(), sql);
  std::vector<nlohmann::json> rows;
  int n = sqlite3_column_count(s.get());
  while (s.Step(store.db())) {
    nlohmann::json row = nlohmann::json::object();
    for (int i = 0; i < n; ++i) {
      row[sqlite3_column_name(s.get(), i)] = s.Column(i);
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

std::vector<RunRecord> ReadRuns(Store& store, const std::string& where) {
  std::vector<RunRecord> runs;
  for (const nlohmann::json& row :
       Query(store, "SELECT * FROM runs" +
                        (where.empty() ? "" : " WHERE " + where) +
                        " ORDER BY problem, problem_label, intervals, method, "
                        "seed, repetition, run_key")) {
    RunRecord r;
    for (const auto& [name, value] : row.items()) {
      std::optional<Field> f = FindField(name);
      if (!f) continue;
      if (Spec(*f).type == FieldType::kJson && value.is_string()) {
        nlohmann::json parsed =
            nlohmann::json::parse(value.get<std::string>(), nullptr,
                                  /*allow_exceptions=*/false);
        // Text that is not JSON (written by hand) stays the text it is.
        r.Set(*f, parsed.is_discarded() ? value : parsed);
      } else {
        r.Set(*f, value);
      }
    }
    runs.push_back(std::move(r));
  }
  return runs;
}

int64_t Store::BeginExperiment(const ExperimentInfo& info) {
  const nlohmann::json& p = Provenance();
  Statement s(
      db_,
      "INSERT INTO experiments (suite_name, suite_path, suite_hash, "
      "suite_text, host, cpu, cores, compiler, build_tag, git_revision, "
      "trajbench_version, plugins, jobs, shard, filter, resume, "
      "command, cells, started, state) VALUES (?, ?, ?, ?, ?, ?, ?, ?, "
      "?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, 'running')");
  std::vector<nlohmann::json> v = {
      info.suite->name,
      info.suite->path,
      info.suite->hash,
      info.suite->text,
      p.value("host", ""),
      p.value("cpu", ""),
      p.value("cores", 0),
      p.value("compiler", ""),
      p.value("build_tag", ""),
      p.value("git_revision", ""),
      p.value("trajbench_version", ""),
      info.plugins.dump(),
      info.jobs,
      info.shard,
      info.filter,
      info.resume ? 1 : 0,
      info.command,
      static_cast<int64_t>(info.suite->cells.size()),
      Now()};
  for (size_t i = 0; i < v.size(); ++i) s.Bind(static_cast<int>(i + 1), v[i]);
  s.Step(db_);
  return sqlite3_last_insert_rowid(db_);
}

void Store::EndExperiment(int64_t id, const std::string& state) {
  Statement s(db_, "UPDATE experiments SET ended = ?, state = ? WHERE id = ?");
  s.Bind(1, Now());
  s.Bind(2, state);
  s.Bind(3, id);
  s.Step(db_);
}

std::set<std::string> Store::RecordedKeys() {
  std::set<std::string> keys;
  // A worker that a stop signal ended (an earlier runner's stop) is no
  // result: --resume runs it again.
  for (const auto& r :
       Query(*this, fmt::format("SELECT run_key FROM runs WHERE NOT (status = "
                                "'crashed' AND signal IN ({}, {}, {}))",
                                SIGHUP, SIGINT, SIGTERM))) {
    keys.insert(r["run_key"].get<std::string>());
  }
  return keys;
}

void Store::RecordRun(int64_t experiment, RunRecord record) {
  record.Set(Field::experiment_id, experiment);
  record.Set(Field::host, Provenance().value("host", ""));
  record.Set(Field::finished, Now());
  const std::string key = record.Text(Field::run_key);
  const std::vector<FieldSpec>& fields = RunFields();
  std::string names, marks;
  for (const FieldSpec& f : fields) {
    names += names.empty() ? "" : ", ";
    names += f.name;
    marks += marks.empty() ? "?" : ", ?";
  }
  Exec("BEGIN IMMEDIATE");
  try {
    {
      Statement s(db_, "INSERT OR REPLACE INTO runs (" + names + ") VALUES (" +
                           marks + ")");
      for (size_t i = 0; i < fields.size(); ++i) {
        s.Bind(static_cast<int>(i + 1),
               ColumnValue(fields[i], record[fields[i].field]));
      }
      s.Step(db_);
    }
    {
      Statement del(db_, "DELETE FROM iterations WHERE run_key = ?");
      del.Bind(1, key);
      del.Step(db_);
      Statement del2(db_, "DELETE FROM trajectories WHERE run_key = ?");
      del2.Bind(1, key);
      del2.Step(db_);
    }
    {
      // `step` numbers the records in order: a solver's own iteration
      // counter may repeat (outer and inner loops, restarts).
      Statement s(
          db_, "INSERT INTO iterations VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?)");
      int step = 0;
      auto real = [](double v) {
        return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v);
      };
      for (const IterationRecord& h : record.history) {
        sqlite3_reset(s.get());
        s.Bind(1, key);
        s.Bind(2, step++);
        s.Bind(3, h.iteration);
        s.Bind(4, real(h.objective));
        s.Bind(5, real(h.primal_infeasibility));
        s.Bind(6, real(h.dual_infeasibility));
        s.Bind(7, real(h.mu));
        s.Bind(8, real(h.primal_step));
        s.Bind(9, real(h.dual_step));
        s.Bind(10, real(h.regularization));
        s.Step(db_);
      }
    }
    const nlohmann::json& t = record.trajectory;
    if (t.is_object()) {
      Statement s(db_,
                  "INSERT INTO trajectories VALUES (?, ?, ?, ?, ?, ?, ?, ?, "
                  "?, ?, ?, ?, ?, ?)");
      s.Bind(1, key);
      s.Bind(2, t.value("nx", 0));
      s.Bind(3, t.value("nu", 0));
      s.Bind(4, t.value("t", nlohmann::json::array()).dump());
      s.Bind(5, t.value("x", nlohmann::json::array()).dump());
      s.Bind(6, t.value("u", nlohmann::json::array()).dump());
      s.Bind(7, t.value("state_names", nlohmann::json::array()).dump());
      s.Bind(8, t.value("control_names", nlohmann::json::array()).dump());
      s.Bind(9, t.value("bounds", nlohmann::json::object()).dump());
      s.Bind(10, t.value("dense_t", nlohmann::json::array()).dump());
      s.Bind(11, t.value("dense_x", nlohmann::json::array()).dump());
      s.Bind(12, t.value("dense_u", nlohmann::json::array()).dump());
      // Null where the problem has no analytic solution.
      auto optional = [&](const char* key) {
        return t.contains(key) ? nlohmann::json(t[key].dump())
                               : nlohmann::json();
      };
      s.Bind(13, optional("analytic_x"));
      s.Bind(14, optional("analytic_u"));
      s.Step(db_);
    }
    Exec("COMMIT");
  } catch (...) {
    Rollback();
    throw;
  }
}

int64_t Store::Merge(const std::string& other) {
  int64_t other_builds = 0;
  {
    // Opening checks that it is a trajbench database of this schema.
    Store in(other, StoreMode::kReadOnly);
    in.CheckIntegrity();
  }
  Statement attach(db_, "ATTACH DATABASE ? AS src");
  attach.Bind(1, other);
  attach.Step(db_);
  try {
    std::string same;
    for (const FieldSpec& f : RunFields()) {
      if (f.field == Field::experiment_id) continue;
      same += fmt::format("{}o.{} IS i.{}", same.empty() ? "" : " AND ", f.name,
                          f.name);
    }
    auto conflicts =
        Query(*this,
              "SELECT i.run_key AS run_key FROM src.runs i JOIN main.runs o "
              "ON o.run_key = i.run_key WHERE NOT (" +
                  same + ") LIMIT 10");
    if (!conflicts.empty()) {
      std::string keys;
      for (const auto& c : conflicts) {
        keys += ' ';
        keys += c["run_key"].get<std::string>();
      }
      throw StoreError(fmt::format(
          "'{}' has runs whose key is already recorded with different "
          "results:{}",
          other, keys));
    }
    // Rows of the same cell (by name) from another build: new keys, kept
    // beside the others, and said.
    for (const auto& r : Query(
             *this,
             "SELECT COUNT(*) AS n FROM src.runs i WHERE NOT EXISTS (SELECT 1 "
             "FROM main.runs o WHERE o.run_key = i.run_key) AND EXISTS "
             "(SELECT 1 FROM main.runs o WHERE o.problem_label = "
             "i.problem_label AND o.intervals = i.intervals AND o.knots IS "
             "i.knots AND o.method = i.method AND o.seed = i.seed AND "
             "o.repetition = i.repetition AND o.build IS NOT i.build)")) {
      other_builds = r["n"].get<int64_t>();
    }
    Exec("BEGIN IMMEDIATE");
    try {
      int64_t offset = 0;
      for (const auto& r :
           Query(*this,
                 "SELECT COALESCE(MAX(id), 0) AS m FROM main.experiments")) {
        offset = r["m"].get<int64_t>();
      }
      std::string ecols =
          "suite_name, suite_path, suite_hash, suite_text, host, cpu, cores, "
          "compiler, build_tag, git_revision, trajbench_version, plugins, "
          "jobs, "
          "shard, filter, resume, command, cells, started, ended, state";
      Exec(
          fmt::format("INSERT INTO main.experiments (id, {0}) SELECT id + {1}, "
                      "{0} FROM src.experiments",
                      ecols, offset));
      std::string rcols;
      std::string sel;
      for (const FieldSpec& f : RunFields()) {
        rcols += rcols.empty() ? "" : ", ";
        rcols += f.name;
        sel += sel.empty() ? "" : ", ";
        sel += f.field == Field::experiment_id
                   ? fmt::format("experiment_id + {}", offset)
                   : std::string(f.name);
      }
      Exec(
          fmt::format("INSERT OR IGNORE INTO main.runs ({}) SELECT {} FROM "
                      "src.runs",
                      rcols, sel));
      Exec(
          "INSERT OR IGNORE INTO main.iterations SELECT * FROM src.iterations");
      Exec(
          "INSERT OR IGNORE INTO main.trajectories SELECT * FROM "
          "src.trajectories");
      Exec("COMMIT");
    } catch (...) {
      Rollback();
      throw;
    }
  } catch (...) {
    Exec("DETACH DATABASE src");
    throw;
  }
  Exec("DETACH DATABASE src");
  return other_builds;
}

}  // namespace trajbench::host
