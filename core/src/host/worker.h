// Isolated runs: every cell runs in its own child process, forked from the
// runner without exec, as RunIsolated's children are (isolate.h).
//
// The worker has the cell and its plugins' records in memory (the fork's
// copy of the runner's): with the BLAS and OpenMP threads pinned to the
// cell's `threads` before any plugin library loads (by the runner, in its
// environment, or by the worker), it loads the cell's plugin libraries
// (found loaded when it comes from the zygote, below), runs RunOne and writes
// the run record as one JSON line (RecordToJson of the spec and run fields,
// plus "trajectory": knots, states, controls when asked) to its result channel,
// file descriptor kResultFd, never to stdout: stdout and stderr belong to
// the plugins and are kept as bounded tails; stdin is /dev/null. A worker
// that ends without writing its result (a plugin that calls exit) is an
// error, whatever it printed. The parent enforces the wall-time limit
// (SIGTERM to the worker's process group, then SIGKILL after the grace
// period); the child sets RLIMIT_AS to the memory limit before it loads a
// library. Whatever happens to the worker becomes a result: a signal is
// `crashed`, the limit is `timeout`, exhausted memory is `out_of_memory`,
// with the signal or message and the tail of its stderr.
//
// Why no exec: an exec'd worker paid the executable's start (the dynamic
// linker, libstdc++, fmt, yaml-cpp, SQLite, static initialization) and read
// its request through a pipe, per cell; results/benchmarks.md has the
// figures.
//
// The zygote: loading and binding the plugin libraries (dlopen with
// RTLD_NOW, Ipopt's with MUMPS, BLAS and LAPACK) was the largest part of a
// worker's own cost, paid again by every cell. A pool therefore forks one
// child of the runner, the zygote, which loads the libraries of the pool's
// whole plan once (after the runner pinned the thread counts) and then forks
// each worker from itself on request: the worker finds its libraries mapped
// and bound, and runs exactly as a worker forked from the runner does
// (ServeCell). No plugin code runs in the runner still: what a library does
// when it loads happens in the zygote. The runner passes each worker's
// pipes to the zygote (SCM_RIGHTS over a socket pair); the zygote reaps its
// workers and reports each one's wait status, resource usage and end time;
// the runner keeps the deadlines and kills by process group as before. The
// memory limit covers the preloaded libraries: a worker whose address space
// at its start already exceeds the limit is out_of_memory with both sizes.
// Without a zygote (it could not start or ended, or TRAJBENCH_WORKER_ZYGOTE=0
// in the runner's environment) every worker is forked from the runner and
// loads its own libraries.
#ifndef TRAJBENCH_HOST_WORKER_H_
#define TRAJBENCH_HOST_WORKER_H_

#include <sys/resource.h>
#include <sys/types.h>

#include <chrono>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "host/loader.h"
#include "host/record.h"
#include "host/suite.h"

namespace trajbench::host {

// The worker's exit code when an allocation fails (its new-handler).
inline constexpr int kExitOutOfMemory = 86;

// The file descriptor of a worker's result channel.
inline constexpr int kResultFd = 3;

// The worker side, in the forked child: runs `cell` with the libraries of
// `plugins` (each once) and writes its record to `result_fd`. Returns the
// exit code (0 whenever a result was written).
int ServeCell(const Cell& cell, const std::vector<const PluginRecord*>& plugins,
              bool trajectory, int result_fd);

// What became of one cell.
struct Outcome {
  Cell cell;
  // Its run record: the worker's run fields (or, when the worker gave none,
  // the runner's account: status, native_message and error), the cell's
  // fields (SetCellFields) and how the process ended (wall_time, cpu_time,
  // exit_code, signal, stderr_tail, stdout_tail), with the verdict
  // completed (CompleteVerdict).
  RunRecord record;

  // The signal that ended the worker, or 0.
  int Signal() const;
};

inline constexpr size_t kStderrTail = 4000;

// One cell a pool may run, and the plugins whose libraries its worker loads
// (each library once; their build ids as the runner's discovery found them).
struct Job {
  const Cell* cell = nullptr;
  std::vector<const PluginRecord*> plugins;
};

// Runs cells in up to `jobs` workers at a time. Single-threaded: Wait polls
// every worker's pipes and deadlines.
class WorkerPool {
 public:
  // Call from a single-threaded process (fork without exec). `plan`: every
  // job the pool may start; its cells and records must outlive the pool,
  // unchanged (the zygote reads its copy of them). Starts the zygote with
  // the plan's libraries, unless the plan is empty or TRAJBENCH_WORKER_ZYGOTE
  // is 0.
  WorkerPool(int jobs, bool store_trajectory, std::vector<Job> plan);
  ~WorkerPool();  // Kills what still runs, and the zygote.

  // Whether workers are forked from the zygote (with its libraries loaded).
  bool preloaded() const;

  bool full() const { return static_cast<int>(running_.size()) >= jobs_; }
  bool empty() const { return running_.empty(); }
  int running() const { return static_cast<int>(running_.size()); }
  // The running cells, each with the seconds since its worker started.
  std::vector<std::pair<const Cell*, double>> Running() const;

  // Starts a worker for the plan's job `job`.
  void Start(size_t job);
  // Waits up to `seconds` (returns early when a worker ends, or when
  // interrupted by a signal) and returns the cells that finished.
  std::vector<Outcome> Wait(double seconds);
  // Kills every running worker (SIGKILL to its group) and reaps it, and
  // ends the zygote; their results are discarded.
  void KillAll();

 private:
  using Clock = std::chrono::steady_clock;
  class Zygote;
  struct Child {
    Cell cell;
    pid_t pid = -1;
    bool from_zygote = false;  // Reaped by the zygote, which reports it.
    bool zygote_lost = false;  // The zygote ended before it reported.
    int out_fd = -1, err_fd = -1, res_fd = -1;
    int pid_fd = -1;  // pidfd_open(2) of the worker, or -1.
    std::string out, err, res;
    Clock::time_point start, deadline, kill_at;
    bool terminated = false;  // SIGTERM sent at the deadline.
    bool killed = false;      // SIGKILL sent after the grace period.
  };
  Outcome Finish(Child& child, int wait_status, const rusage& usage,
                 Clock::time_point ended);
  // The record of what the worker said, or of what became of it when it
  // said nothing readable.
  // `exit_code`: -1 unless it exited; `signal`: 0 unless a signal ended it.
  static RunRecord Account(const Child& child, int exit_code, int signal);

  // Forks the worker of `job` from this process.
  pid_t ForkWorker(size_t job, int out, int err, int res);

  int jobs_;
  bool store_trajectory_;
  std::vector<Job> plan_;
  std::unique_ptr<Zygote> zygote_;
  std::vector<Child> running_;
};

// True for the signals that stop a process from outside (SIGHUP, SIGINT,
// SIGTERM, SIGKILL): a worker they end while its runner is being stopped
// was stopped, not crashed, and is not recorded; rows an earlier runner
// recorded as crashed by SIGHUP, SIGINT or SIGTERM are not results either
// (Store::RecordedKeys leaves them to --resume).
bool StoppedFromOutside(int signal);

// Points this process's stdout at its stderr, so that whatever plugins
// print cannot mix with a machine-readable output, and returns a descriptor
// (close-on-exec) on the original stdout for that output. For
// `trajbench solve --json`.
int DivertStdout();

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_WORKER_H_
