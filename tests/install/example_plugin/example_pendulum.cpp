// An out-of-tree problem plugin whose point Hessians run derivative code
// generated at build time, as the built-in problems' do
// (../../../problems/problems.cpp). check_generated.cpp checks that the
// code applies (OcpProblem would fall back to SecondOrder silently).
#include "example_pendulum.h"

#include <trajbench/plugin.h>
// After the model: the generated specialization names it.
#include "example_generated_derivatives.h"

TRAJBENCH_PLUGIN(trajbench::OcpProblem<
                 example::Pendulum,
                 trajbench::generated::PointDerivatives<example::Pendulum>>);
