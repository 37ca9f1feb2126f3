// The interior point's KKT system factorized through the stage view
// (plugins/solvers/common/block_kkt.h) on cart-pole, N = 50 ... 3200:
// Hermite-Simpson (separated) and multiple shooting with RK4. The matrix is
// K at the NLP's initial point with multipliers 0.1, D_w = 1, D_c = 1e-8;
// one factorization, and one solve, per iteration. The block elimination
// costs O(N): the time per factorization divided by N stays flat.
//
//   build/bin/trajbench_kkt_benchmark [--benchmark_filter=REGEX]
//       [--benchmark_repetitions=3]
#include <benchmark/benchmark.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "block_kkt.h"
#include "build_plugins.h"
#include "host/loader.h"
#include "trajbench/transcription.h"

namespace trajbench {
namespace {

struct Fixture {
  host::Instance<Problem> problem;
  host::Instance<Transcription> transcription;
  std::unique_ptr<TranscribedNlp> nlp;
  std::unique_ptr<solvers::BlockKkt> kkt;
  std::vector<double> jac, hess, d_w, d_c, rhs;
};

using benchmarks::Plugins;

std::unique_ptr<Fixture> Make(const std::string& transcription,
                              const host::OptionList& options, int n) {
  auto f = std::make_unique<Fixture>();
  const host::Registry& reg = Plugins();
  f->problem = host::Registry::Create<Problem>(
      reg.Require(PluginKind::kProblem, "cartpole"), {});
  f->transcription = host::Registry::Create<Transcription>(
      reg.Require(PluginKind::kTranscription, transcription), options);
  const ProblemInfo& info = f->problem->info();
  const Grid grid = Grid::Uniform(n);
  const Trajectory guess =
      DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  std::string error;
  f->nlp.reset(f->transcription->Transcribe(*f->problem, grid, guess, &error));
  if (!f->nlp) throw std::runtime_error(error);
  StageView view;
  if (!f->nlp->Stages(&view)) throw std::runtime_error("no stage view");
  const NlpDims d = f->nlp->dims();
  std::vector<int> jr(d.nnz_jac), jc(d.nnz_jac), hr(d.nnz_hess), hc(d.nnz_hess);
  f->nlp->JacobianStructure(jr.data(), jc.data());
  f->nlp->HessianStructure(hr.data(), hc.data());
  std::vector<double> z(d.n), lambda(d.m, 0.1);
  f->nlp->InitialPoint(z.data());
  f->jac.resize(d.nnz_jac);
  f->hess.resize(d.nnz_hess);
  if (f->nlp->EvalJacobian(z.data(), f->jac.data()) != EvalStatus::kOk ||
      f->nlp->EvalHessian(z.data(), 1.0, lambda.data(), f->hess.data()) !=
          EvalStatus::kOk) {
    throw std::runtime_error(f->nlp->last_error());
  }
  f->d_w.assign(d.n, 1.0);
  f->d_c.assign(d.m, 1e-8);
  f->rhs.assign(d.n + d.m, 1.0);
  f->kkt = std::make_unique<solvers::BlockKkt>(view, d, jr.data(), jc.data(),
                                               hr.data(), hc.data());
  return f;
}

void Factorize(benchmark::State& state, const std::string& transcription,
               const host::OptionList& options) {
  const int n = static_cast<int>(state.range(0));
  auto f = Make(transcription, options, n);
  for (auto _ : state) {
    f->kkt->Factorize(f->jac.data(), f->hess.data(), f->d_w.data(),
                      f->d_c.data());
    benchmark::ClobberMemory();
  }
  state.SetComplexityN(n);
  state.counters["stages"] = f->kkt->num_stages();
}

void Solve(benchmark::State& state, const std::string& transcription,
           const host::OptionList& options) {
  const int n = static_cast<int>(state.range(0));
  auto f = Make(transcription, options, n);
  f->kkt->Factorize(f->jac.data(), f->hess.data(), f->d_w.data(),
                    f->d_c.data());
  std::vector<double> x = f->rhs;
  for (auto _ : state) {
    x = f->rhs;
    f->kkt->Solve(x.data());
    benchmark::DoNotOptimize(x.data());
  }
  state.SetComplexityN(n);
}

void Register() {
  struct Variant {
    const char* label;
    const char* transcription;
    host::OptionList options;
  };
  static const std::vector<Variant> variants = {
      {"hermite-simpson", "hermite-simpson", {}},
      {"multiple-shooting-rk4", "multiple-shooting", {{"integrator", "rk4"}}},
  };
  for (const Variant& v : variants) {
    for (auto [what, fn] :
         {std::pair{"factorize", &Factorize}, std::pair{"solve", &Solve}}) {
      benchmark::RegisterBenchmark(
          (std::string("BlockKkt/") + what + "/" + v.label).c_str(),
          [fn = fn, &v](benchmark::State& s) {
            fn(s, v.transcription, v.options);
          })
          ->RangeMultiplier(2)
          ->Range(50, 3200)
          ->Complexity(benchmark::oN)
          ->Unit(benchmark::kMicrosecond)
          ->MeasureProcessCPUTime()
          ->UseRealTime();
    }
  }
}

}  // namespace
}  // namespace trajbench

int main(int argc, char** argv) {
  trajbench::Register();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
