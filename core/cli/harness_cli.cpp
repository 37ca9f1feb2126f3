#include "harness_cli.h"

#include <fstream>
#include <iostream>

#include "host/loader.h"
#include "host/report.h"
#include "host/runner.h"
#include "host/store.h"
#include "host/worker.h"

namespace trajbench::cli {

struct HarnessCommands::State {
  std::vector<std::string>* plugin_dirs = nullptr;
  CLI::App* run = nullptr;
  CLI::App* worker = nullptr;
  CLI::App* merge = nullptr;
  CLI::App* report = nullptr;
  host::RunOptions run_options;
  bool no_trajectories = false;
  std::string merge_out;
  std::vector<std::string> merge_in;
  std::string report_db, report_format = "md", report_out;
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
      ->check(CLI::NonNegativeNumber);
  s_->run->add_flag("--resume", o.resume,
                    "Run only the cells not yet recorded in the database");
  s_->run->add_option("--shard", o.shard, "Run shard K of N (K/N, 1-based)");
  s_->run->add_option("--filter", o.filter,
                      "Only cells matching FIELD=GLOB[,FIELD!=GLOB...]");
  s_->run->add_flag("--dry-run", o.dry_run,
                    "Print the expanded matrix and run nothing");
  s_->run->add_flag("--no-trajectories", s_->no_trajectories,
                    "Do not store the trajectories");
  s_->run->add_option("--progress-interval", o.progress_interval,
                      "Seconds between progress lines when not on a terminal");

  // Hidden (empty group): the child side of an isolated run.
  s_->worker = app.add_subcommand("worker", "")->group("");

  s_->merge = app.add_subcommand("merge", "Merge results databases");
  s_->merge->add_option("out", s_->merge_out, "Output database")->required();
  s_->merge->add_option("in", s_->merge_in, "Input databases")->required();

  s_->report = app.add_subcommand("report", "Tables from a results database");
  s_->report->add_option("db", s_->report_db, "Results database")->required();
  s_->report
      ->add_option("--format", s_->report_format, "md, csv, json or latex")
      ->check(CLI::IsMember({"md", "csv", "json", "latex"}));
  s_->report->add_option("--out", s_->report_out, "Write to this file");
}

std::optional<int> HarnessCommands::Dispatch(int argc, char** argv) {
  try {
    if (s_->worker->parsed()) return host::WorkerMain();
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
      return host::MergeDatabases(s_->merge_out, s_->merge_in);
    }
    if (s_->report->parsed()) {
      std::string text = host::Report(s_->report_db, s_->report_format);
      if (s_->report_out.empty()) {
        std::cout << text;
      } else {
        std::ofstream out(s_->report_out);
        out << text;
        if (!out) {
          std::cerr << "trajbench report: cannot write " << s_->report_out
                    << "\n";
          return 1;
        }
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
