// The cost of one evaluation of each NLP function of each transcription on
// cart-pole, N = 50 ... 1600, and for single shooting the adjoint gradient
// against the gradient through the full forward sensitivities (dx/du).
//
//   build/bin/trajbench_benchmarks [--benchmark_filter=REGEX]
//       [--benchmark_format=json] [--benchmark_repetitions=3]
//
// Benchmarks are registered at run time, from the plugins found in the
// build's plugin directory. Each iteration evaluates at one of two points in
// turn, so that transcriptions that cache per point (the shooting methods)
// pay for their simulation every time.
#include <benchmark/benchmark.h>

#include <random>

#include "build_plugins.h"
#include "host/loader.h"
#include "trajbench/stage_view.h"

namespace trajbench {
namespace {

struct Variant {
  std::string label;
  std::string transcription;
  host::OptionList options;
  // The NLP wrapped once more in its own stage view (WithStages): beside
  // the plain variant, what one row permutation costs per evaluation.
  bool restaged = false;
};

const std::vector<Variant>& Variants() {
  static const std::vector<Variant> v = {
      {"hermite-simpson", "hermite-simpson", {}},
      {"hermite-simpson-compressed",
       "hermite-simpson",
       {{"form", "compressed"}}},
      {"trapezoid", "direct-transcription", {{"rule", "trapezoid"}}},
      {"multiple-shooting-rk4", "multiple-shooting", {{"integrator", "rk4"}}},
      {"multiple-shooting-rk4-restaged",
       "multiple-shooting",
       {{"integrator", "rk4"}},
       true},
      {"hermite-simpson-restaged", "hermite-simpson", {}, true},
      {"single-shooting-rk4", "single-shooting", {{"integrator", "rk4"}}},
      {"single-shooting-rk4-forward-gradient",
       "single-shooting",
       {{"integrator", "rk4"}, {"gradient", "forward"}}},
  };
  return v;
}

using benchmarks::Plugins;

struct Fixture {
  host::Instance<Problem> problem;
  host::Instance<Transcription> transcription;
  std::unique_ptr<TranscribedNlp> nlp;
  std::vector<double> z[2], lambda, out;
};

std::unique_ptr<Fixture> Make(const Variant& v, int n) {
  auto f = std::make_unique<Fixture>();
  const auto& reg = Plugins();
  f->problem = host::Registry::Create<Problem>(
      reg.Require(PluginKind::kProblem, "cartpole"), {});
  f->transcription = host::Registry::Create<Transcription>(
      reg.Require(PluginKind::kTranscription, v.transcription), v.options);
  const ProblemInfo& info = f->problem->info();
  Grid grid = Grid::Uniform(n);
  Trajectory guess =
      DefaultGuess(info, grid.Times(info.initial_time, info.final_time));
  std::string error;
  f->nlp.reset(f->transcription->Transcribe(*f->problem, grid, guess, &error));
  if (!f->nlp) throw std::runtime_error(error);
  const NlpDims d = f->nlp->dims();
  if (v.restaged) {
    StageView view;
    if (!f->nlp->Stages(&view)) throw std::runtime_error("no stage view");
    std::vector<int> stages(d.n, -1);
    for (int k = 0; k < view.num_stages(); ++k) {
      std::fill(stages.begin() + view.var_begin[k],
                stages.begin() + view.var_begin[k + 1], k);
    }
    f->nlp = WithStages(std::move(f->nlp), stages);
  }
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.1);
  for (auto& z : f->z) {
    z.resize(d.n);
    f->nlp->InitialPoint(z.data());
    for (double& x : z) x += noise(rng);
  }
  f->lambda.resize(d.m);
  for (double& l : f->lambda) l = noise(rng);
  f->out.resize(std::max({d.n, d.m, d.nnz_jac, d.nnz_hess, 1}));
  return f;
}

enum class Function { kF, kGradF, kG, kJacobian, kHessian };
const char* Name(Function f) {
  switch (f) {
    case Function::kF:
      return "f";
    case Function::kGradF:
      return "grad_f";
    case Function::kG:
      return "g";
    case Function::kJacobian:
      return "jacobian";
    case Function::kHessian:
      return "hessian";
  }
  return "";
}

void Evaluate(benchmark::State& state, const Variant& v, Function fn) {
  std::unique_ptr<Fixture> f = Make(v, static_cast<int>(state.range(0)));
  if (fn == Function::kHessian && !f->nlp->has_hessian()) {
    state.SkipWithError("no Hessian");
    return;
  }
  int which = 0;
  for (auto _ : state) {
    const double* z = f->z[which].data();
    which ^= 1;
    EvalStatus s = EvalStatus::kOk;
    switch (fn) {
      case Function::kF:
        s = f->nlp->EvalF(z, f->out.data());
        break;
      case Function::kGradF:
        s = f->nlp->EvalGradF(z, f->out.data());
        break;
      case Function::kG:
        s = f->nlp->EvalG(z, f->out.data());
        break;
      case Function::kJacobian:
        s = f->nlp->EvalJacobian(z, f->out.data());
        break;
      case Function::kHessian:
        s = f->nlp->EvalHessian(z, 1.0, f->lambda.data(), f->out.data());
        break;
    }
    if (s != EvalStatus::kOk) {
      state.SkipWithError(f->nlp->last_error());
      return;
    }
    benchmark::DoNotOptimize(f->out.data());
  }
  const NlpDims d = f->nlp->dims();
  state.counters["N"] = static_cast<double>(state.range(0));
  state.counters["n"] = d.n;
  state.counters["nnz_jac"] = d.nnz_jac;
  state.SetComplexityN(state.range(0));
}

// One call of a problem's point functions (the elementals every
// transcription evaluates once per collocation point or integrator stage):
// f, f with its Jacobian, and the weighted point Hessian of
// mu^T f + w L, at 64 points of x and u drawn from N(0, 0.3^2) (t the
// initial time), in turn.
enum class Point { kDynamics, kJacobian, kHessian };

void EvaluatePoint(benchmark::State& state, const std::string& problem,
                   Point which) {
  const auto& reg = Plugins();
  host::Instance<Problem> p = host::Registry::Create<Problem>(
      reg.Require(PluginKind::kProblem, problem), {});
  const ProblemInfo& info = p->info();
  const int nx = info.nx(), nu = info.nu(), nz = nx + nu + 1;
  constexpr int kPoints = 64;
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0, 0.3);
  std::vector<double> x(kPoints * nx), u(kPoints * nu), mu(nx), out(nz * nz);
  for (double& v : x) v = noise(rng);
  for (double& v : u) v = noise(rng);
  for (double& v : mu) v = noise(rng);
  const double t = info.initial_time;
  int k = 0;
  for (auto _ : state) {
    const double* xk = x.data() + k * nx;
    const double* uk = u.data() + k * nu;
    k = (k + 1) % kPoints;
    EvalStatus s = EvalStatus::kOk;
    switch (which) {
      case Point::kDynamics:
        s = p->Dynamics(t, xk, uk, out.data(), nullptr);
        break;
      case Point::kJacobian:
        s = p->Dynamics(t, xk, uk, out.data(), out.data() + nx);
        break;
      case Point::kHessian:
        s = p->PointHessian(t, xk, uk, mu.data(), 0.5, nullptr, out.data());
        break;
    }
    if (s != EvalStatus::kOk) {
      state.SkipWithError(p->last_error());
      return;
    }
    benchmark::DoNotOptimize(out.data());
  }
}

void RegisterAll() {
  for (const char* problem : {"cartpole", "acrobot-swingup"}) {
    for (auto [which, name] : {std::pair{Point::kDynamics, "dynamics"},
                               std::pair{Point::kJacobian, "jacobian"},
                               std::pair{Point::kHessian, "hessian"}}) {
      benchmark::RegisterBenchmark(
          (std::string("point/") + problem + "/" + name).c_str(),
          [problem, which](benchmark::State& s) {
            EvaluatePoint(s, problem, which);
          })
          ->Unit(benchmark::kNanosecond);
    }
  }
  for (const Variant& v : Variants()) {
    for (Function fn : {Function::kF, Function::kGradF, Function::kG,
                        Function::kJacobian, Function::kHessian}) {
      if (v.label.find("forward-gradient") != std::string::npos &&
          fn != Function::kGradF) {
        continue;
      }
      // A family without results crashes Google Benchmark's complexity fit.
      const auto& rec =
          Plugins().Require(PluginKind::kTranscription, v.transcription);
      if (fn == Function::kHessian && !(rec.capabilities & kProvidesHessian)) {
        continue;
      }
      benchmark::RegisterBenchmark(
          (v.label + "/" + Name(fn)).c_str(),
          [v, fn](benchmark::State& s) { Evaluate(s, v, fn); })
          ->RangeMultiplier(2)
          ->Range(50, 1600)
          ->Unit(benchmark::kMicrosecond)
          ->Complexity();
    }
  }
}

}  // namespace
}  // namespace trajbench

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  trajbench::RegisterAll();
  benchmark::AddCustomContext("problem", "cartpole");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
