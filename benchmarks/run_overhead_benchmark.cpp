// The harness's own cost per run: one `trajbench solve --json` process,
// from its start to its exit, minus the solve. The time of each iteration
// (manual time, wall) is
//
//   overhead = process wall time - solve_time,
//
// solve_time (the solver's call) as the run's JSON reports it: what is left
// is process start, plugin discovery and loading, option checks, the
// transcription's NLP build and the initial guess (setup_time and
// init_time, given as counters), the harness's metrics and the JSON.
// overhead_cpu_ms: the process's CPU time (user + system, from wait4) minus
// the run's solve CPU time.
//
// Side by side in one program, on cart-pole (Hermite-Simpson, Ipopt, the
// problem's grid): with the discovery cache warm (what every command after
// the first pays) and with it disabled (TRAJBENCH_CACHE_DIR empty: every
// library read in a child of its own, as the first command pays).
//
// Beside them, the floor every process of this executable pays
// (BM_ProcessFloor), and the suite runner's cost per cell (a worker's wall
// time, fork to reap, minus its solve), with Ipopt and with a solver that
// loads no library of its own (BM_WorkerOverhead): workers forked from the
// zygote, which has loaded the run's libraries, and, side by side, forked
// from the runner (TRAJBENCH_WORKER_ZYGOTE=0), each loading its own.
// runner_ms_per_cell: the `run` process's wall time minus its cells', per
// cell (the executable's start, the suite's check, the zygote's start, the
// store), with the discovery cache warm; its fixed part a longer suite
// spreads thinner.
//
//   build/bin/trajbench_run_overhead_benchmark --benchmark_repetitions=5
#include <benchmark/benchmark.h>
#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

extern char** environ;

namespace {

struct Process {
  double wall = 0;  // Seconds.
  double cpu = 0;   // User + system seconds of the child.
  nlohmann::json out;
};

// Runs the trajbench binary with `args` and TRAJBENCH_CACHE_DIR=cache_dir,
// and parses its stdout as JSON if `json`.
Process Run(const std::vector<std::string>& args, const std::string& cache,
            bool json = true) {
  std::vector<std::string> env_text;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::string(*e).rfind("TRAJBENCH_CACHE_DIR=", 0) != 0) {
      env_text.push_back(*e);
    }
  }
  env_text.push_back("TRAJBENCH_CACHE_DIR=" + cache);
  std::vector<char*> env, argv;
  for (std::string& e : env_text) env.push_back(e.data());
  env.push_back(nullptr);
  std::string bin = TRAJBENCH_BINARY;
  std::vector<std::string> argv_text = args;
  argv.push_back(bin.data());
  for (std::string& a : argv_text) argv.push_back(a.data());
  argv.push_back(nullptr);

  int out[2];
  if (pipe(out) != 0) throw std::runtime_error("pipe failed");
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, out[1], 1);
  posix_spawn_file_actions_addclose(&actions, out[0]);
  posix_spawn_file_actions_addopen(&actions, 2, "/dev/null", O_WRONLY, 0);
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, bin.c_str(), &actions, nullptr, argv.data(),
                             env.data());
  posix_spawn_file_actions_destroy(&actions);
  close(out[1]);
  if (rc != 0) {
    close(out[0]);
    throw std::runtime_error("cannot start " + bin);
  }
  std::string text;
  char buf[1 << 16];
  for (ssize_t n; (n = read(out[0], buf, sizeof buf)) > 0;) text.append(buf, n);
  close(out[0]);
  int status = 0;
  struct rusage usage {};
  wait4(pid, &status, 0, &usage);
  Process p;
  p.wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0)
               .count();
  auto seconds = [](const timeval& t) { return t.tv_sec + 1e-6 * t.tv_usec; };
  p.cpu = seconds(usage.ru_utime) + seconds(usage.ru_stime);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    throw std::runtime_error(bin + " " + args.at(0) + " failed");
  }
  if (json) p.out = nlohmann::json::parse(text);
  return p;
}

void BM_SolveProcessOverhead(benchmark::State& state, bool cached) {
  const std::vector<std::string> args = {
      "solve",           "--problem", "cartpole", "--transcription",
      "hermite-simpson", "--solver",  "ipopt",    "--json"};
  const std::string cache =
      cached ? (std::filesystem::temp_directory_path() /
                ("trajbench-overhead-cache-" + std::to_string(getpid())))
                   .string()
             : "";
  Run(args, cache);  // Warms the cache (and the file system's).
  double solve = 0, setup = 0, init = 0, overhead_cpu = 0;
  for (auto _ : state) {
    const Process p = Run(args, cache);
    const double s = p.out.at("solve_time").get<double>();
    const double u = p.out.at("setup_time").get<double>();
    const double g = p.out.at("init_time").get<double>();
    state.SetIterationTime(p.wall - s);
    solve += s;
    setup += u;
    init += g;
    overhead_cpu += p.cpu - p.out.at("solve_cpu_time").get<double>();
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["overhead_cpu_ms"] = 1e3 * overhead_cpu / n;
  state.counters["solve_ms"] = 1e3 * solve / n;
  state.counters["setup_ms"] = 1e3 * setup / n;
  state.counters["init_ms"] = 1e3 * init / n;
  if (cached) std::filesystem::remove_all(cache);
}

BENCHMARK_CAPTURE(BM_SolveProcessOverhead, cache_warm, true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);
BENCHMARK_CAPTURE(BM_SolveProcessOverhead, no_cache, false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);

// The floor under every command: a `trajbench schema` process (exec, the
// dynamic loader with libstdc++, fmt, yaml-cpp and SQLite, static
// initialization, the command line, exit), which loads no plugin.
void BM_ProcessFloor(benchmark::State& state) {
  for (auto _ : state) {
    const Process p = Run({"schema"}, "", /*json=*/false);
    state.SetIterationTime(p.wall);
    state.counters["cpu_ms"] = 1e3 * p.cpu;
  }
}

// The suite runner's cost per cell: one `trajbench run` of the same cell
// repeated 20 times with one worker; per cell, the worker's wall time as the
// runner measured it (fork to reap) minus its solve_time, from the store.
// The time of the iteration is the median over the 20 cells. With Ipopt,
// and with gradient descent (20 iterations), which loads no library beyond
// its plugin: the difference is what loading Ipopt, MUMPS and LAPACK costs.
void BM_WorkerOverhead(benchmark::State& state, const char* solver,
                       bool zygote) {
  namespace fs = std::filesystem;
  const fs::path dir =
      fs::temp_directory_path() /
      ("trajbench-worker-overhead-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string suite = (dir / "suite.yaml").string();
  std::ofstream(suite) << "name: worker-overhead\n"
                          "problems: [cartpole]\n"
                          "transcriptions: [hermite-simpson]\n"
                       << "solvers: [" << solver
                       << "]\n"
                          "tolerances: {max_iterations: 20}\n"
                          "repetitions: 20\n";
  std::vector<double> overhead, cpu;
  double runner = 0;
  // The discovery cache filled first (`plugins` reads every library), as
  // every command after the first finds it.
  Run({"plugins"}, dir.string(), /*json=*/false);
  for (auto _ : state) {
    const std::string db = (dir / "runs.db").string();
    fs::remove(db);
    if (!zygote) setenv("TRAJBENCH_WORKER_ZYGOTE", "0", 1);
    const Process run = Run({"run", suite, "--db", db, "--jobs", "1"},
                            dir.string(), /*json=*/false);
    unsetenv("TRAJBENCH_WORKER_ZYGOTE");
    const Process report =
        Run({"report", db, "--format", "json"}, dir.string());
    overhead.clear();
    cpu.clear();
    runner = run.wall;
    for (const nlohmann::json& r : report.out.at("runs")) {
      runner -= r.at("wall_time").get<double>();
      overhead.push_back(r.at("wall_time").get<double>() -
                         r.at("solve_time").get<double>());
      cpu.push_back(r.at("cpu_time").get<double>() -
                    r.at("solve_cpu_time").get<double>());
    }
    if (overhead.size() != 20) throw std::runtime_error("expected 20 runs");
    std::sort(overhead.begin(), overhead.end());
    std::sort(cpu.begin(), cpu.end());
    state.SetIterationTime(overhead[10]);
  }
  state.counters["overhead_cpu_ms"] = 1e3 * cpu[10];
  state.counters["cells"] = static_cast<double>(overhead.size());
  state.counters["runner_ms_per_cell"] =
      1e3 * runner / static_cast<double>(overhead.size());
  fs::remove_all(dir);
}

BENCHMARK(BM_ProcessFloor)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(20);
BENCHMARK_CAPTURE(BM_WorkerOverhead, ipopt, "ipopt", true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_WorkerOverhead, ipopt_no_zygote, "ipopt", false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_WorkerOverhead, gradient_descent, "gradient-descent", true)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);
BENCHMARK_CAPTURE(BM_WorkerOverhead, gradient_descent_no_zygote,
                  "gradient-descent", false)
    ->UseManualTime()
    ->Unit(benchmark::kMillisecond)
    ->Iterations(1);

}  // namespace

BENCHMARK_MAIN();
