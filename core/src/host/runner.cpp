#include "host/runner.h"

#include <fmt/format.h>
#include <fmt/ranges.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <limits>
#include <map>
#include <set>

#include "host/provenance.h"
#include "host/store.h"
#include "host/suite.h"
#include "host/verdict.h"
#include "host/worker.h"
#include "trajbench/numbers.h"

namespace trajbench::host {
namespace {

volatile sig_atomic_t g_stop = 0;

void OnSignal(int) { g_stop = 1; }

std::string Clock(double seconds) {
  long s = static_cast<long>(seconds + 0.5);
  if (s >= 3600)
    return fmt::format("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60);
  return fmt::format("{}:{:02}", s / 60, s % 60);
}

}  // namespace

std::string EstimateRemaining(size_t remaining, const std::vector<double>& ages,
                              double mean_cell_seconds, int jobs) {
  if (remaining == 0 || std::isnan(mean_cell_seconds) || jobs < 1) return "-";
  // The cells not started at the mean, and what the running ones have left
  // of it, spread over the jobs.
  double left =
      mean_cell_seconds *
      static_cast<double>(remaining - std::min(remaining, ages.size()));
  bool past = false;
  for (double age : ages) {
    left += std::max(0.0, mean_cell_seconds - age);
    past |= age > mean_cell_seconds;
  }
  // Only running cells are left and one is past the mean: no estimate, not
  // one that counts down to 0 and stays there.
  if (past && remaining <= ages.size()) return "?";
  return Clock(left / jobs);
}

namespace {

std::string CellLine(const Cell& c) {
  return fmt::format("{}  {:<24} N={:<4} {:<40} seed={} rep={}", c.key,
                     c.problem.label, c.intervals, c.Method(), c.seed,
                     c.repetition);
}

// "K/N" with 1 <= K <= N, both range-checked (sscanf's %d would wrap
// 4294967297 to 1): --shard, and the shard an experiment recorded.
bool ParseShard(const std::string& text, int* k, int* n) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return false;
  const std::optional<int> a =
      ParseInt(std::string_view(text).substr(0, slash));
  const std::optional<int> b =
      ParseInt(std::string_view(text).substr(slash + 1));
  if (!a || !b) return false;
  *k = *a;
  *n = *b;
  return *k >= 1 && *n >= 1 && *k <= *n;
}

}  // namespace

int RunSuite(const RunOptions& opt) {
  // No plugin code runs in the runner: libraries are read, and the suite's
  // problems constructed, in child processes; the runs in workers.
  Registry registry(Loading::kIsolated);
  registry.UseDiscoveryCache(DiscoveryCacheFile(), false);
  registry.LoadAll(opt.plugin_dirs);
  for (const LoadFailure& f : registry.failures()) {
    std::cerr << "trajbench run: plugin " << f.path
              << " not loaded: " << f.reason << "\n";
  }
  Suite suite = LoadSuiteIsolated(opt.suite, registry, DefaultSetDirs());

  std::vector<Cell> cells = suite.cells;
  if (!opt.filter.empty()) {
    CellFilter filter(opt.filter);
    std::vector<Cell> kept;
    for (const Cell& c : cells) {
      if (filter.Matches(c)) kept.push_back(c);
    }
    cells = std::move(kept);
  }
  if (!opt.shard.empty()) {
    int k = 0, n = 0;
    if (!ParseShard(opt.shard, &k, &n)) {
      throw UsageError(
          fmt::format("--shard '{}': expected K/N with 1 <= K <= N <= {}",
                      opt.shard, std::numeric_limits<int>::max()));
    }
    cells = Shard(cells, k, n);
  }

  int skipped = 0;
  for (const Cell& c : cells) skipped += c.skip_reason.empty() ? 0 : 1;
  if (opt.dry_run) {
    fmt::print(
        "suite {} ({}): {} cells, {} to run, {} skipped by capability, "
        "{} excluded\n",
        suite.name, suite.path, cells.size(), cells.size() - skipped, skipped,
        suite.excluded);
    for (const Cell& c : cells) {
      if (c.skip_reason.empty()) fmt::print("  {}\n", CellLine(c));
    }
    if (skipped > 0) {
      fmt::print("skipped:\n");
      for (const Cell& c : cells) {
        if (!c.skip_reason.empty()) {
          fmt::print("  {}\n    {}\n", CellLine(c), c.skip_reason);
        }
      }
    }
    return 0;
  }

  std::string db =
      opt.db.empty() ? std::filesystem::path(opt.suite).stem().string() + ".db"
                     : opt.db;
  int jobs = opt.jobs > 0
                 ? opt.jobs
                 : std::max(1, static_cast<int>(sysconf(_SC_NPROCESSORS_ONLN)));
  try {
    WriterLock lock(db);
    Store store(db);
    std::set<std::string> recorded;
    if (opt.resume) recorded = store.RecordedKeys();
    std::vector<Cell> todo;
    for (const Cell& c : cells) {
      if (!recorded.count(c.key)) todo.push_back(c);
    }
    // Repetition-major: every cell's first run, then every cell's second,
    // and so on, so that a cell's repetitions spread over the whole run and
    // a change in the machine's load shows as spread, not as a shift of
    // some cells (as Google Benchmark's random interleaving does).
    std::stable_sort(todo.begin(), todo.end(),
                     [](const Cell& a, const Cell& b) {
                       return a.repetition < b.repetition;
                     });

    ExperimentInfo info;
    info.suite = &suite;
    info.jobs = jobs;
    info.shard = opt.shard;
    info.filter = opt.filter;
    info.resume = opt.resume;
    info.command = opt.command;
    info.plugins = nlohmann::json::array();
    for (const auto& p : registry.plugins()) {
      nlohmann::json identity = p.Identity();
      identity["kind"] = PluginKindName(p.kind);
      info.plugins.push_back(std::move(identity));
    }
    int64_t experiment = store.BeginExperiment(info);

    struct sigaction sa {};
    sa.sa_handler = OnSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = 0;  // No SA_RESTART: poll returns at once.
    struct sigaction old_int {
    }, old_term{}, old_hup{};
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    // A closed terminal or session (SIGHUP) stops the runner as SIGTERM does.
    sigaction(SIGHUP, &sa, &old_hup);
    // A worker that dies before reading its request must not kill the
    // runner through SIGPIPE; the write then fails and the worker's end is
    // recorded as usual.
    struct sigaction ignore {
    }, old_pipe{};
    ignore.sa_handler = SIG_IGN;
    sigemptyset(&ignore.sa_mask);
    sigaction(SIGPIPE, &ignore, &old_pipe);
    // A file-size limit (RLIMIT_FSIZE) is a write error that the store
    // reports, not a signal that ends the runner with nothing said.
    struct sigaction old_xfsz {};
    sigaction(SIGXFSZ, &ignore, &old_xfsz);
    g_stop = 0;

    const bool live = opt.live_progress == 1 ||
                      (opt.live_progress == -1 && isatty(STDERR_FILENO));
    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] {
      return std::chrono::duration<double>(std::chrono::steady_clock::now() -
                                           start)
          .count();
    };
    const size_t total = todo.size();
    size_t done = 0, failures = 0;
    double last_line = 0;
    double worker_seconds = 0;  // Wall time of the finished workers.
    size_t timed = 0;           // Finished workers (skips are not).
    // The suite's BLAS and OpenMP thread count (limits.threads), set once
    // here, where no library reads it: each worker forked from this process
    // finds its environment as it needs it (PinLinearAlgebraThreads).
    if (!todo.empty()) PinLinearAlgebraThreads(todo.front().threads);
    // Every cell to run, with its plugins: the pool's zygote loads their
    // libraries once, after the pin.
    std::vector<Job> plan(todo.size());
    for (size_t i = 0; i < todo.size(); ++i) {
      const Cell& c = todo[i];
      plan[i].cell = &c;
      if (!c.skip_reason.empty()) continue;
      plan[i].plugins = {
          &registry.Require(PluginKind::kProblem, c.problem.name),
          &registry.Require(PluginKind::kTranscription, c.transcription.name),
          &registry.Require(PluginKind::kSolver, c.solver.name),
          &registry.Require(PluginKind::kInitializer, c.initializer.name)};
    }
    WorkerPool pool(jobs, opt.trajectories, std::move(plan));
    auto progress = [&](bool final) {
      const double t = elapsed();
      const auto running = pool.Running();
      std::vector<double> ages;
      for (const auto& r : running) ages.push_back(r.second);
      const std::string eta =
          final ? "-"
                : EstimateRemaining(total - done, ages,
                                    timed ? worker_seconds / timed : NAN, jobs);
      std::string line =
          fmt::format("[{}/{}] {} failed, {} running, elapsed {}, ETA {}", done,
                      total, failures, running.size(), Clock(t), eta);
      if (!final && !running.empty()) {
        // The cell that has run longest.
        auto longest = std::max_element(
            running.begin(), running.end(),
            [](const auto& a, const auto& b) { return a.second < b.second; });
        line += fmt::format("; longest: {} N={} {} ({})",
                            longest->first->problem.label,
                            longest->first->intervals, longest->first->Method(),
                            Clock(longest->second));
      }
      if (live) {
        std::cerr << "\r\033[K" << line << (final ? "\n" : "") << std::flush;
      } else if (final || t - last_line >= opt.progress_interval) {
        std::cerr << line << "\n";
        last_line = t;
      }
    };
    auto record = [&](Outcome o) {
      o.record.Set(Field::jobs, jobs);
      o.record.Set(Field::concurrent, jobs > 1);
      store.RecordRun(experiment, o.record);
      ++done;
      if (const double w = o.record.Real(Field::wall_time); !std::isnan(w)) {
        worker_seconds += w;
        ++timed;
      }
      if (o.record.Text(Field::verdict) == VerdictName(Verdict::kFailed)) {
        ++failures;
        // On a terminal too: above the progress line, which is redrawn.
        std::cerr << fmt::format(
            "{}  {} {} N={} {}: {}\n", live ? "\r\033[K" : "",
            o.record.Text(Field::status), o.cell.problem.label,
            o.cell.intervals, o.cell.Method(),
            o.record.Text(Field::native_message));
      }
    };

    std::cerr << fmt::format(
        "trajbench run: suite {}: {} cells ({} already recorded), {} jobs{}, "
        "workers forked from {}, database {}\n",
        suite.name, cells.size(), cells.size() - total, jobs,
        jobs > 1 ? " (timings taken under concurrency)" : "",
        pool.preloaded() ? "a zygote with the run's libraries loaded"
                         : "the runner",
        db);
    size_t next = 0;
    // A run that cannot be recorded (a full disk) ends the experiment:
    // what is recorded stays, the experiment is marked failed.
    std::string write_error;
    try {
      while (!g_stop && (next < todo.size() || !pool.empty())) {
        while (!g_stop && next < todo.size() && !pool.full()) {
          const size_t job = next++;
          const Cell& c = todo[job];
          if (!c.skip_reason.empty()) {
            Outcome o;
            o.cell = c;
            o.record.Set(Field::status, "skipped");
            o.record.Set(Field::native_message, c.skip_reason);
            SetCellFields(c, &o.record);
            CompleteVerdict(&o.record);
            record(o);
            continue;
          }
          pool.Start(job);
        }
        if (pool.empty()) continue;
        for (const Outcome& o : pool.Wait(1.0)) {
          // Workers run in their own process group: a Ctrl-C does not reach
          // them, so a run that ended is a result even after the signal. But
          // one that a stop signal ended too (scancel signals every process
          // of the job) was stopped, not crashed: it is left for --resume.
          if (g_stop && StoppedFromOutside(o.Signal())) continue;
          record(o);
        }
        progress(false);
      }
    } catch (const StoreError& e) {
      write_error = e.what();
    }
    const bool interrupted = g_stop != 0;
    pool.KillAll();
    progress(true);
    sigaction(SIGINT, &old_int, nullptr);
    sigaction(SIGTERM, &old_term, nullptr);
    sigaction(SIGHUP, &old_hup, nullptr);
    sigaction(SIGPIPE, &old_pipe, nullptr);
    sigaction(SIGXFSZ, &old_xfsz, nullptr);
    if (!write_error.empty()) {
      std::string marked = "marked failed";
      lock.ReleaseReserve();  // Room to mark it, if the disk is full.
      try {
        store.EndExperiment(experiment, "failed");
      } catch (const StoreError& e) {
        marked =
            fmt::format("left as running (marking it failed: {})", e.what());
      }
      std::cerr << fmt::format(
          "trajbench run: cannot record a run: {}\ntrajbench run: stopped "
          "after {} recorded runs, which stay recorded; experiment {} {}; "
          "--resume continues once there is room\n",
          write_error, done, experiment, marked);
      return 1;
    }
    store.EndExperiment(experiment, interrupted ? "interrupted" : "completed");
    std::cerr << fmt::format(
        "trajbench run: {} {} runs ({} failed) in {}; database {}\n",
        interrupted ? "interrupted after" : "recorded", done, failures,
        Clock(elapsed()), db);
    return interrupted ? 130 : 0;
  } catch (const StoreError& e) {
    std::cerr << "trajbench: " << e.what() << "\n";
    return 1;
  }
}

namespace {

// Every shard set among the databases must be whole: for a suite (name,
// hash and filter) run as N shards, each shard K/N completed in one of them
// (a shard interrupted and then resumed to the end counts). Returns what is
// missing, one line per set, or empty.
std::string ShardSetGaps(const std::vector<std::string>& in) {
  struct Set {
    std::string suite;
    int n = 0;
    std::set<int> completed;
    std::map<int, std::string> seen;  // K -> a state, "completed" preferred.
  };
  std::map<std::string, Set> sets;
  for (const std::string& path : in) {
    Store input(path, StoreMode::kReadOnly);
    for (const nlohmann::json& e :
         Query(input,
               "SELECT suite_name, suite_hash, filter, shard, state FROM "
               "experiments WHERE shard IS NOT NULL AND shard != ''")) {
      const std::string shard = e["shard"].get<std::string>();
      int k = 0, n = 0;
      if (!ParseShard(shard, &k, &n)) continue;
      const auto text = [&](const char* key) {
        return e[key].is_string() ? e[key].get<std::string>() : "";
      };
      Set& set = sets[fmt::format("{}|{}|{}|{}", text("suite_name"),
                                  text("suite_hash"), text("filter"), n)];
      set.suite = text("suite_name") +
                  (text("filter").empty() ? "" : " --filter " + text("filter"));
      set.n = n;
      const std::string state = text("state");
      if (state == "completed") set.completed.insert(k);
      if (!set.seen.count(k) || state == "completed") set.seen[k] = state;
    }
  }
  std::string gaps;
  for (const auto& [id, set] : sets) {
    std::vector<std::string> missing;
    for (int k = 1; k <= set.n; ++k) {
      if (set.completed.count(k)) continue;
      auto it = set.seen.find(k);
      missing.push_back(
          it == set.seen.end()
              ? fmt::format("{}/{} missing", k, set.n)
              : fmt::format("{}/{} {}", k, set.n,
                            it->second.empty() ? "unfinished" : it->second));
    }
    if (!missing.empty()) {
      gaps += fmt::format("\n  suite {} in {} shards: {}", set.suite, set.n,
                          fmt::join(missing, ", "));
    }
  }
  return gaps;
}

}  // namespace

int MergeDatabases(const std::string& out, const std::vector<std::string>& in,
                   bool partial) {
  try {
    // Every input is checked before the output is created or touched.
    for (const std::string& path : in) {
      Store input(path, StoreMode::kReadOnly);
      input.CheckIntegrity();
    }
    // Shards already merged into the output count.
    std::vector<std::string> all = in;
    if (std::filesystem::exists(out)) all.push_back(out);
    if (const std::string gaps = ShardSetGaps(all); !gaps.empty()) {
      if (!partial) {
        throw UsageError(
            "merge: the shard set is not complete; nothing merged (--partial "
            "merges it anyway):" +
            gaps);
      }
      std::cerr << "trajbench merge: merging an incomplete shard set "
                   "(--partial):"
                << gaps << "\n";
    }
    WriterLock lock(out);
    Store store(out);
    for (const std::string& path : in) {
      const int64_t other_builds = store.Merge(path);
      std::cerr << "trajbench merge: " << path << " merged into " << out
                << "\n";
      if (other_builds > 0) {
        std::cerr << "trajbench merge: " << other_builds << " run(s) of "
                  << path
                  << " are cells already present from another build of a "
                     "plugin or of trajbench; both kept, under their own "
                     "keys (column build)\n";
      }
    }
    return 0;
  } catch (const StoreError& e) {
    std::cerr << "trajbench merge: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace trajbench::host
