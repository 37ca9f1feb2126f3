#include "harness_cli.h"

#include <cmath>
#include <fstream>
#include <iostream>
#include <limits>

#include "host/compare.h"
#include "host/loader.h"
#include "host/report.h"
#include "host/runner.h"
#include "host/store.h"
#include "trajbench/numbers.h"

namespace trajbench::cli {

CLI::Validator FiniteAtLeast(double min, bool strict) {
  return CLI::Validator(
      [min, strict](std::string& text) -> std::string {
        const std::optional<double> number = ParseReal(text);
        if (!number || !std::isfinite(*number)) {
          return "'" + text + "' is not a finite number";
        }
        const double v = *number;
        if (strict ? v <= min : v < min) {
          return "'" + text + "' must be " + (strict ? "above " : "at least ") +
                 CLI::detail::to_string(min);
        }
        return "";
      },
      strict ? "FINITE > " + CLI::detail::to_string(min)
             : "FINITE >= " + CLI::detail::to_string(min));
}

CLI::Validator IntInRange(int min, int max) {
  return CLI::Validator(
      [min, max](std::string& text) -> std::string {
        const std::optional<int> v = ParseInt(text);
        if (!v) return "'" + text + "' is not an integer in the range of int";
        if (*v < min || *v > max) {
          return "'" + text + "' is out of range [" + std::to_string(min) +
                 ", " + std::to_string(max) + "]";
        }
        return "";
      },
      "INT in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
}

struct HarnessCommands::State {
  std::vector<std::string>* plugin_dirs = nullptr;
  CLI::App* run = nullptr;
  CLI::App* merge = nullptr;
  CLI::App* report = nullptr;
  CLI::App* compare = nullptr;
  host::RunOptions run_options;
  bool no_trajectories = false;
  std::string merge_out;
  std::vector<std::string> merge_in;
  bool merge_partial = false;
  std::string report_db, report_format = "md", report_out,
                         report_table = "runs";
  host::ReportSelection report_selection;
  std::string compare_a, compare_b, compare_format = "md", compare_out,
                                    compare_fail_on;
};

HarnessCommands::HarnessCommands(CLI::App& app,
                                 std::vector<std::string>& plugin_dirs)
    : s_(std::make_shared<State>()) {
  s_->plugin_dirs = &plugin_dirs;
  host::RunOptions& o = s_->run_options;
  s_->run = app.add_subcommand("run", "Run a suite into a results database");
  s_->run->add_option("--plugin-dir", plugin_dirs,
                      "Search this directory for plugins first (repeatable)");
  s_->run->add_option("suite", o.suite, "Suite file (YAML)")->required();
  s_->run->add_option("--db", o.db,
                      "Results database (default: SUITE-STEM.db)");
  s_->run
      ->add_option("--jobs,-j", o.jobs,
                   "Parallel workers (default: the number of cores)")
      ->check(IntInRange(0, std::numeric_limits<int>::max()));
  s_->run->add_flag("--resume", o.resume,
                    "Run only the cells not yet recorded in the database");
  s_->run->add_option("--shard", o.shard, "Run shard K of N (K/N, 1-based)");
  s_->run->add_option("--filter", o.filter,
                      "Only cells matching FIELD=GLOB[,FIELD!=GLOB...]");
  s_->run->add_flag("--dry-run", o.dry_run,
                    "Print the expanded matrix and run nothing");
  s_->run->add_flag("--no-trajectories", s_->no_trajectories,
                    "Do not store the trajectories");
  s_->run
      ->add_option("--progress-interval", o.progress_interval,
                   "Seconds between progress lines when not on a terminal")
      ->check(FiniteAtLeast(0, false));

  // Hidden (empty group): the child side of an isolated run.

  s_->merge = app.add_subcommand("merge", "Merge results databases");
  s_->merge->add_option("out", s_->merge_out, "Output database")->required();
  s_->merge->add_option("in", s_->merge_in, "Input databases")->required();
  s_->merge->add_flag("--partial", s_->merge_partial,
                      "Merge a shard set with shards missing or unfinished");

  s_->report = app.add_subcommand("report", "Tables from a results database");
  s_->report->add_option("db", s_->report_db, "Results database")->required();
  s_->report
      ->add_option("--format", s_->report_format,
                   "md, csv, json, latex (tables for a paper: booktabs, "
                   "siunitx) or html (one self-contained page with charts)")
      ->check(CLI::IsMember({"md", "csv", "json", "latex", "html"}));
  s_->report->add_option("--out", s_->report_out, "Write to this file");
  s_->report
      ->add_option("--table", s_->report_table,
                   "With --format csv: runs (default), iterations or "
                   "trajectories")
      ->check(CLI::IsMember({"runs", "iterations", "trajectories"}));
  s_->report->add_option(
      "--filter", s_->report_selection.filter,
      "Only runs matching FIELD=GLOB[,FIELD!=GLOB...] (run's fields, and "
      "every scalar field of trajbench schema)");
  s_->report->add_option("--problem", s_->report_selection.problem,
                         "Only runs of the problems matching this glob");
  s_->report
      ->add_option("--columns", s_->report_selection.columns,
                   "FIELD,...: the runs' columns (csv, json) or the "
                   "per-problem tables' after N and method (md, latex)")
      ->delimiter(',');

  s_->compare = app.add_subcommand(
      "compare", "Compare two results (databases or baseline files)");
  s_->compare->add_option("a", s_->compare_a, "A: database or baseline.json")
      ->required();
  s_->compare->add_option("b", s_->compare_b, "B: database or baseline.json")
      ->required();
  s_->compare->add_option("--format", s_->compare_format, "md, csv or json")
      ->check(CLI::IsMember({"md", "csv", "json"}));
  s_->compare->add_option("--out", s_->compare_out, "Write to this file");
  s_->compare
      ->add_option("--fail-on", s_->compare_fail_on,
                   "regression: exit 1 if B regresses on A "
                   "(core/src/host/compare.h)")
      ->check(CLI::IsMember({"regression"}));
}

std::optional<int> HarnessCommands::Dispatch(int argc, char** argv) {
  try {
    if (s_->run->parsed()) {
      host::RunOptions o = s_->run_options;
      o.plugin_dirs = *s_->plugin_dirs;
      o.trajectories = !s_->no_trajectories;
      for (int i = 0; i < argc; ++i) {
        if (i) o.command += ' ';
        o.command += argv[i];
      }
      return host::RunSuite(o);
    }
    if (s_->merge->parsed()) {
      return host::MergeDatabases(s_->merge_out, s_->merge_in,
                                  s_->merge_partial);
    }
    // Prints or writes a command's text output; false if it cannot.
    auto emit = [](const std::string& text, const std::string& path,
                   const char* command) {
      if (path.empty()) {
        std::cout << text;
        return true;
      }
      std::ofstream out(path);
      out << text;
      if (!out) {
        std::cerr << "trajbench " << command << ": cannot write " << path
                  << "\n";
        return false;
      }
      return true;
    };
    if (s_->report->parsed()) {
      std::string text = host::Report(s_->report_db, s_->report_format,
                                      s_->report_table, s_->report_selection);
      return emit(text, s_->report_out, "report") ? 0 : 1;
    }
    if (s_->compare->parsed()) {
      host::CompareResult r =
          host::Compare(s_->compare_a, s_->compare_b, s_->compare_format);
      if (!emit(r.text, s_->compare_out, "compare")) return 1;
      if (s_->compare_fail_on == "regression" && r.regressions > 0) {
        std::cerr << "trajbench compare: " << r.regressions
                  << " cell(s) regressed\n";
        return 1;
      }
      return 0;
    }
  } catch (const host::UsageError& e) {
    std::cerr << "trajbench: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "trajbench: " << e.what() << "\n";
    return 1;
  }
  return std::nullopt;
}

}  // namespace trajbench::cli
