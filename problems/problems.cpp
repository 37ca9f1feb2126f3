// The built-in problem library: one plugin library holding every problem of
// this folder. Each problem is one header (its model, written once,
// templated on the scalar); this file registers them.
#include "cartpole.h"
#include "double_integrator.h"
#include "trajbench/plugin.h"

TRAJBENCH_PLUGIN(trajbench::OcpProblem<trajbench::problems::DoubleIntegrator>,
                 trajbench::OcpProblem<trajbench::problems::Cartpole>);
