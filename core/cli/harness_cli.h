// The harness subcommands of `trajbench`: run, merge, report, compare (the
// hidden worker is dispatched by main.cpp before the command line is
// built). Kept apart from main.cpp, which only dispatches.
#ifndef TRAJBENCH_CLI_HARNESS_CLI_H_
#define TRAJBENCH_CLI_HARNESS_CLI_H_

#include <CLI/CLI.hpp>
#include <optional>
#include <string>
#include <vector>

namespace trajbench::cli {

// A real option that must be finite and at least `min` (above it when
// `strict`). CLI11's own range checks let NaN through.
CLI::Validator FiniteAtLeast(double min, bool strict);

// An integer option within [min, max], read by trajbench::ParseInt: the
// command line, suites and option values share one number parser.
CLI::Validator IntInRange(int min, int max);

class HarnessCommands {
 public:
  // Adds the subcommands; --plugin-dir values go to `plugin_dirs`.
  HarnessCommands(CLI::App& app, std::vector<std::string>& plugin_dirs);
  // After parsing: the exit code of the harness subcommand that was given,
  // or nullopt if none was.
  std::optional<int> Dispatch(int argc, char** argv);

 private:
  struct State;
  std::shared_ptr<State> s_;
};

}  // namespace trajbench::cli

#endif  // TRAJBENCH_CLI_HARNESS_CLI_H_
