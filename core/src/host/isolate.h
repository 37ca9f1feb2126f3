// Plugin code that the runner needs before any worker exists (loading a
// library and reading its description, constructing problems to check a
// suite) runs in a forked child process: a library that crashes, hangs or
// exits there is an error with its reason, and the calling process goes on.
//
// Not thread-safe: call from a single-threaded process (fork). A suite's
// workers are forked the same way (worker.h).
#ifndef TRAJBENCH_HOST_ISOLATE_H_
#define TRAJBENCH_HOST_ISOLATE_H_

#include <functional>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

namespace trajbench::host {

// The child did not answer: it was killed by a signal, exited without an
// answer, or gave none within the time allowed (then it is killed). The
// message says which, with the last breadcrumb the child left.
class IsolationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Seconds a child may take: TRAJBENCH_LOAD_TIMEOUT if set (a positive
// number), else 30.
double IsolationTimeout();

// Runs `body` in a forked child process (its own process group) and returns
// the JSON it returns. An exception thrown by `body` is rethrown here with
// its message: UsageError as UsageError (exit code 2), PluginError as
// PluginError, anything else as std::runtime_error. Throws IsolationError
// if the child gives no answer. `timeout_seconds` counts wall time.
nlohmann::json RunIsolated(const std::function<nlohmann::json()>& body,
                           double timeout_seconds);

// In a child forked without exec (RunIsolated's, a suite's worker): ends
// it with `code` once its buffered output is written, without the exit
// handlers and static destructors that belong to the parent's state. Under
// AddressSanitizer it first checks for leaks, as a process's exit does.
[[noreturn]] void ExitForkedChild(int code);

// Closes every file descriptor >= `first`: in a forked child, what the
// parent had open (close_range(2), or one by one where it is missing).
void CloseDescriptorsFrom(int first);

// In a child of RunIsolated: tells the parent what the child is about to
// do, so that a crash or hang names it. Elsewhere: does nothing.
void Breadcrumb(const std::string& what);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_ISOLATE_H_
