// Writes the derivative code of example::Pendulum (trajbench/codegen.h) to
// the header named by its argument: run by the build before
// example_pendulum.cpp is compiled (CMakeLists.txt).
#include <trajbench/codegen.h>

#include "example_pendulum.h"

int main(int argc, char** argv) {
  return trajbench::codegen::WriteGeneratedHeader(
      argc, argv, "generate_example_derivatives.cpp",
      {trajbench::codegen::GenerateWithDefaults<example::Pendulum>(
          "::example::Pendulum")});
}
