// Exits 0 if the problem plugin's OcpProblem (example_pendulum.cpp) uses
// its generated derivative code, 1 (with a message) if it falls back.
#include <iostream>

#include "example_pendulum.h"
// After the model: the generated specialization names it.
#include "example_generated_derivatives.h"

int main() {
  using Generated = trajbench::generated::PointDerivatives<example::Pendulum>;
  const trajbench::OcpProblem<example::Pendulum, Generated> problem(
      trajbench::Options::Resolve(example::Pendulum::Meta().options, {},
                                  false));
  if (!problem.uses_generated_code()) {
    std::cerr << "example-pendulum: the generated derivative code does not "
                 "apply\n";
    return 1;
  }
  std::cout << "example-pendulum: generated derivative code in use\n";
  return 0;
}
