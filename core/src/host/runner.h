// The suite runner behind `trajbench run`, and `trajbench merge`.
#ifndef TRAJBENCH_HOST_RUNNER_H_
#define TRAJBENCH_HOST_RUNNER_H_

#include <cstddef>
#include <string>
#include <vector>

namespace trajbench::host {

struct RunOptions {
  std::string suite;
  std::string db;       // Default: <suite stem>.db in the working directory.
  int jobs = 0;         // 0: the number of cores.
  bool resume = false;  // Run only keys not yet in the database.
  std::string shard;    // "K/N", 1 <= K <= N, or empty.
  std::string filter;   // CellFilter expression, or empty.
  bool dry_run = false;
  bool trajectories = true;  // Store each run's trajectory.
  // Progress: -1 auto (a live line on a terminal), 0 plain lines, 1 live.
  int live_progress = -1;
  double progress_interval = 10;  // Seconds between plain progress lines.
  std::vector<std::string> plugin_dirs;
  std::string command;  // For the experiment's record.
};

// Runs a suite. Returns the exit code: 0 completed (whatever the runs'
// statuses), 130 interrupted (SIGINT/SIGTERM: finished runs are kept and the
// experiment is marked interrupted), 1 the store failed. Throws UsageError
// (exit 2) for a malformed suite, filter or shard.
int RunSuite(const RunOptions& options);

// The progress line's ETA: `remaining` cells not yet recorded, of which
// ages.size() are running (each with its seconds so far), at
// mean_cell_seconds per cell (NaN: none finished yet) over `jobs` workers.
// "-" when there is nothing to estimate; "?" when only running cells are
// left and one has run past the mean (the estimate would sit at 0:00).
std::string EstimateRemaining(size_t remaining, const std::vector<double>& ages,
                              double mean_cell_seconds, int jobs);

// Merges databases into `out` (created if missing). Every input is checked
// first (a trajbench database that passes its integrity check), and so is
// every shard set among them and the output: a suite run as N shards must
// have each shard K/N completed in one of them, else UsageError (exit 2)
// listing the shards missing or unfinished, and nothing is merged, unless
// `partial`. Returns 0, or 1 with a message on stderr when a run key conflicts
// (nothing of that input is merged) or the store fails.
int MergeDatabases(const std::string& out, const std::vector<std::string>& in,
                   bool partial = false);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_RUNNER_H_
