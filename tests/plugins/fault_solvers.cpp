// Solvers that fail the way real code fails, for the isolation tests: one
// dereferences a null pointer, one never returns (and ignores SIGTERM, so
// the runner must escalate to SIGKILL), one allocates without bound, one
// returns NaN, one prints to stdout, one exits. The runner must record each
// as a row (crashed, timeout, out_of_memory, eval_error, its own status,
// error) and go on with the suite. Also a solver that
// needs an exact Hessian and a transcription that provides none, for the
// capability checks.
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <vector>

#include "trajbench/plugin.h"

namespace {

template <class Self>
trajbench::PluginMeta FaultMeta(const char* name, const char* what) {
  trajbench::PluginMeta m;
  m.name = name;
  m.version = "0.0";
  m.description = what;
  return m;
}

class SegfaultSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<SegfaultSolver>("segfault-solver",
                                     "dereferences a null pointer");
  }
  explicit SegfaultSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    volatile int* p = nullptr;
    result->iterations = *p;  // SIGSEGV.
  }
};

class HangSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<HangSolver>("hang-solver",
                                 "never returns and ignores SIGTERM");
  }
  explicit HangSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult*) override {
    signal(SIGTERM, SIG_IGN);
    while (true) pause();
  }
};

class HogSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<HogSolver>("hog-solver",
                                "allocates and touches memory without bound");
  }
  explicit HogSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    std::vector<char*> blocks;
    while (true) {
      char* b = new char[64 << 20];
      std::memset(b, 1, 64 << 20);  // Really use it.
      blocks.push_back(b);
      result->iterations = static_cast<int>(blocks.size());
    }
  }
};

// Claims success at a point full of NaN: the harness must not believe it.
class NanSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<NanSolver>("nan-solver",
                                "returns NaN and says it solved the NLP");
  }
  explicit NanSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    result->z.assign(nlp.dims().n, NAN);
    result->status = trajbench::SolveStatus::kSolved;
    result->native_message = "solved (not really)";
  }
};

// Prints to stdout, as chatty solvers do (Ipopt's own print_level), a
// result-shaped JSON object among its lines, then stops at the initial
// point: the harness must record what it returned (iteration_limit), keep
// the prints as the stdout tail, and never read them as the result.
constexpr char kFakeResult[] =
    R"({"status": "solved", "feasible": true, "objective": -1e9})";

class ChattySolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<ChattySolver>(
        "chatty-solver", "prints a result-shaped line, returns the guess");
  }
  explicit ChattySolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    std::printf("iter    objective    inf_pr\n%s\n", kFakeResult);
    std::fflush(stdout);
    result->z.resize(nlp.dims().n);
    nlp.InitialPoint(result->z.data());
    result->status = trajbench::SolveStatus::kIterationLimit;
    result->native_message = "stopped at once";
  }
};

// Prints a result-shaped object and ends the process with exit(0): no
// result was written, so the run is an error, not what it printed.
class ExitSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<ExitSolver>("exit-solver",
                                 "prints a result-shaped line and exits 0");
  }
  explicit ExitSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult*) override {
    std::printf("%s\n", kFakeResult);
    std::exit(0);
  }
};

// Claims success with a point one entry short: the harness must record an
// error naming both sizes, never `solved`.
class ShortSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<ShortSolver>("short-solver",
                                  "says solved with a point one entry short");
  }
  explicit ShortSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    result->z.assign(nlp.dims().n - 1, 0.0);
    result->status = trajbench::SolveStatus::kSolved;
  }
};

// Leaves a daemon behind (fork, setsid, fork: out of the worker's process
// group and session) that would sleep for 1000 s, its pid written to
// $TRAJBENCH_TEST_DAEMON_PID, then returns the initial point. The harness
// must kill it when the run ends.
class DaemonSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<DaemonSolver>("daemon-solver",
                                   "leaves a daemon behind, returns the guess");
  }
  explicit DaemonSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    const pid_t first = fork();
    if (first == 0) {
      setsid();
      if (fork() == 0) {
        if (const char* file = std::getenv("TRAJBENCH_TEST_DAEMON_PID")) {
          if (FILE* f = std::fopen(file, "w")) {
            std::fprintf(f, "%d\n", static_cast<int>(getpid()));
            std::fclose(f);
          }
        }
        sleep(1000);
      }
      _exit(0);
    }
    waitpid(first, nullptr, 0);
    sleep(1);  // The daemon is up and has written its pid.
    result->z.resize(nlp.dims().n);
    nlp.InitialPoint(result->z.data());
    result->status = trajbench::SolveStatus::kIterationLimit;
    result->native_message = "left a daemon";
  }
};

// Declares that it needs an exact Hessian: a cell with a transcription that
// provides none must be skipped, with the reason, before any worker starts.
class NeedsHessianSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    auto m = FaultMeta<NeedsHessianSolver>("needs-hessian-solver",
                                           "needs an exact Hessian");
    m.capabilities = trajbench::kNeedsExactHessian;
    return m;
  }
  explicit NeedsHessianSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp& nlp, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    result->z.resize(nlp.dims().n);
    nlp.InitialPoint(result->z.data());
    result->status = trajbench::SolveStatus::kIterationLimit;
    result->native_message = "returns the initial point";
  }
};

// A transcription that provides no Hessian (every transcription of the
// build provides one), for the capability test: its cells with
// needs-hessian-solver are skipped before any worker starts, so it is
// never asked to transcribe; if it is, it refuses with a message.
class NoHessianTranscription final : public trajbench::TranscriptionBase {
 public:
  static trajbench::PluginMeta Meta() {
    auto m = FaultMeta<NoHessianTranscription>(
        "no-hessian-transcription",
        "declares no Hessian; refuses to transcribe (capability tests)");
    m.capabilities = trajbench::kSupportsPathConstraints |
                     trajbench::kSupportsBounds |
                     trajbench::kSupportsFreeFinalTime;
    return m;
  }
  explicit NoHessianTranscription(const trajbench::Options&) {}

 protected:
  std::unique_ptr<trajbench::TranscribedNlp> DoTranscribe(
      const trajbench::Problem&, const trajbench::Grid&,
      const trajbench::Trajectory&) override {
    throw std::runtime_error(
        "no-hessian-transcription only declares capabilities");
  }
};

}  // namespace

// C code that ignores a failed malloc: it allocates and touches memory until
// malloc returns null, then writes through the null (SIGSEGV at the limit).
class CHogSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    return FaultMeta<CHogSolver>(
        "c-hog-solver",
        "mallocs without checking until it crashes at the limit");
  }
  explicit CHogSolver(const trajbench::Options&) {}

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult* result) override {
    while (true) {
      char* volatile b = static_cast<char*>(std::malloc(16 << 20));
      std::memset(b, 1, 16 << 20);
      result->iterations += 1;
    }
  }
};

TRAJBENCH_PLUGIN(SegfaultSolver, HangSolver, HogSolver, CHogSolver, NanSolver,
                 ChattySolver, ExitSolver, DaemonSolver, ShortSolver,
                 NeedsHessianSolver, NoHessianTranscription);
