// Shared helpers of the tests: the registry of the build tree's plugins.
#ifndef TRAJBENCH_TESTS_TEST_UTIL_H_
#define TRAJBENCH_TESTS_TEST_UTIL_H_

#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "host/loader.h"
#include "trajbench/problem.h"
#include "trajbench/transcription.h"

namespace trajbench::testing {

// Every plugin of this build (build/lib/trajbench/plugins) and the test
// models (tests/test_models.h), loaded once.
inline const host::Registry& BuildRegistry() {
  static const host::Registry* registry = [] {
    auto* r = new host::Registry;
    r->LoadDirectory(TRAJBENCH_PLUGIN_DIR);
    r->LoadDirectory(TRAJBENCH_TEST_PLUGIN_DIR);
    for (const auto& f : r->failures()) {
      ADD_FAILURE() << f.path << ": " << f.reason;
    }
    return r;
  }();
  return *registry;
}

inline std::vector<std::string> ProblemNames() {
  std::vector<std::string> names;
  for (const auto& p : BuildRegistry().plugins()) {
    if (p.kind == PluginKind::kProblem) names.push_back(p.name);
  }
  return names;
}

// A problem of the build transcribed on the uniform grid of `intervals`
// from its default guess. The problem and the transcription live as long
// as the NLP (which refers to the problem).
struct Transcribed {
  host::Instance<Problem> problem;
  host::Instance<Transcription> transcription;
  std::unique_ptr<TranscribedNlp> nlp;  // Null if Transcribe failed.
  std::string error;                    // Then why.
};

inline Transcribed Transcribe(const std::string& problem,
                              const std::string& transcription,
                              const host::OptionList& options, int intervals) {
  const host::Registry& registry = BuildRegistry();
  Transcribed t;
  t.problem = host::Registry::Create<Problem>(
      registry.Require(PluginKind::kProblem, problem), {});
  t.transcription = host::Registry::Create<Transcription>(
      registry.Require(PluginKind::kTranscription, transcription), options);
  const ProblemInfo& info = t.problem->info();
  const Grid grid = Grid::Uniform(intervals);
  const Trajectory guess =
      DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  t.nlp.reset(t.transcription->Transcribe(*t.problem, grid, guess, &t.error));
  return t;
}

}  // namespace trajbench::testing

#endif  // TRAJBENCH_TESTS_TEST_UTIL_H_
