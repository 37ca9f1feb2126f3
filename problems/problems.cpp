// The built-in problem library: one plugin library holding every problem of
// this folder. Each problem is one header (its model, written once,
// templated on the scalar), listed in models.h; this file registers them,
// each with the derivative code generated for it at build time
// (generate_derivatives.cpp; OcpProblem checks at construction that the
// code is its model's).
#include "models.h"
#include "trajbench/plugin.h"
#include "trajbench_generated_derivatives.h"

#define TRAJBENCH_AS_PROBLEM(Model) \
  trajbench::OcpProblem<            \
      trajbench::problems::Model,   \
      trajbench::generated::PointDerivatives<trajbench::problems::Model>>

TRAJBENCH_PLUGIN(TRAJBENCH_BUILTIN_MODELS(TRAJBENCH_AS_PROBLEM));
