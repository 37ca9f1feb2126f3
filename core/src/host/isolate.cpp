#include "host/isolate.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iostream>

#if defined(__SANITIZE_ADDRESS__)
#include <sanitizer/lsan_interface.h>
#endif

#include "host/loader.h"
#include "trajbench/numbers.h"

namespace trajbench::host {
namespace {

// The write end of the answer pipe in a child of RunIsolated, else -1.
int g_answer_fd = -1;

// One line of the answer pipe: a tag ('@' breadcrumb, '=' answer) and text.
void WriteLine(int fd, char tag, const std::string& text) {
  std::string line(1, tag);
  line.append(text);
  std::replace(line.begin(), line.end(), '\n', ' ');
  line += '\n';
  size_t done = 0;
  while (done < line.size()) {
    ssize_t n = write(fd, line.data() + done, line.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) return;
    done += static_cast<size_t>(n);
  }
}

}  // namespace

void ExitForkedChild(int code) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
#if defined(__SANITIZE_ADDRESS__)
  __lsan_do_leak_check();
#endif
  _exit(code);
}

void CloseDescriptorsFrom(int first) {
  if (close_range(static_cast<unsigned>(first), ~0U, 0) == 0) return;
  // Linux before 5.9.
  rlimit lim{};
  const long last =
      getrlimit(RLIMIT_NOFILE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY
          ? static_cast<long>(lim.rlim_cur)
          : 65536;
  for (long fd = first; fd < last; ++fd) close(static_cast<int>(fd));
}

double IsolationTimeout() {
  if (const char* env = std::getenv("TRAJBENCH_LOAD_TIMEOUT")) {
    const std::optional<double> v = ParseReal(env);
    if (v && std::isfinite(*v) && *v > 0) return *v;
  }
  return 30;
}

void Breadcrumb(const std::string& what) {
  if (g_answer_fd >= 0) WriteLine(g_answer_fd, '@', what);
}

nlohmann::json RunIsolated(const std::function<nlohmann::json()>& body,
                           double timeout_seconds) {
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) {
    throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  }
  // Buffered output would be written twice, by the child too.
  std::fflush(nullptr);
  std::cout.flush();
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("fork: ") + std::strerror(errno));
  }
  if (pid == 0) {
    setpgid(0, 0);  // A kill on timeout reaches what the plugin started.
    close(fds[0]);
    g_answer_fd = fds[1];
    nlohmann::json answer;
    try {
      answer = {{"value", body()}};
    } catch (const UsageError& e) {
      answer = {{"error", "usage"}, {"message", e.what()}};
    } catch (const PluginError& e) {
      answer = {{"error", "plugin"}, {"message", e.what()}};
    } catch (const std::exception& e) {
      answer = {{"error", "other"}, {"message", e.what()}};
    }
    WriteLine(
        fds[1], '=',
        answer.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace));
    ExitForkedChild(0);
  }
  setpgid(pid, pid);
  close(fds[1]);

  std::string text;
  bool timed_out = false;
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(timeout_seconds));
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready =
        poll(&p, 1, static_cast<int>(std::min<long long>(left, 1000)));
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    char buf[65536];
    const ssize_t n = read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // End of file: the child is gone.
    text.append(buf, static_cast<size_t>(n));
  }
  close(fds[0]);
  if (timed_out) kill(-pid, SIGKILL);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!timed_out) kill(-pid, SIGKILL);  // What it left behind.

  // The last breadcrumb, and the answer if there is one.
  std::string crumb;
  nlohmann::json answer;
  size_t at = 0;
  while (at < text.size()) {
    size_t end = text.find('\n', at);
    if (end == std::string::npos) end = text.size();
    const std::string line = text.substr(at, end - at);
    if (!line.empty() && line[0] == '@') crumb = line.substr(1);
    if (!line.empty() && line[0] == '=') {
      answer = nlohmann::json::parse(line.substr(1), nullptr, false);
    }
    at = end + 1;
  }
  const std::string where = crumb.empty() ? "" : " (in " + crumb + ")";
  if (timed_out) {
    throw IsolationError(
        fmt::format("gave no answer within {:g} s{} and was killed "
                    "(TRAJBENCH_LOAD_TIMEOUT sets the limit)",
                    timeout_seconds, where));
  }
  if (WIFSIGNALED(status)) {
    throw IsolationError(fmt::format("crashed with signal {} ({}){}",
                                     WTERMSIG(status),
                                     strsignal(WTERMSIG(status)), where));
  }
  if (!answer.is_object()) {
    throw IsolationError(
        fmt::format("exited with code {} without an answer{}",
                    WIFEXITED(status) ? WEXITSTATUS(status) : -1, where));
  }
  if (answer.contains("value")) return answer["value"];
  const std::string kind = answer.value("error", "other");
  const std::string message = answer.value("message", "");
  if (kind == "usage") throw UsageError(message);
  if (kind == "plugin") throw PluginError(message);
  throw std::runtime_error(message);
}

}  // namespace trajbench::host
