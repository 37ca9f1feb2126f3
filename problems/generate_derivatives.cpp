// Writes the derivative code of the built-in models (trajbench/codegen.h),
// traced with their default parameters, to the header named by its
// argument. Run by the build (CMakeLists.txt) before problems.cpp is
// compiled.
#include "models.h"
#include "trajbench/codegen.h"

#define TRAJBENCH_GENERATE(Model)                                       \
  trajbench::codegen::GenerateWithDefaults<trajbench::problems::Model>( \
      "problems::" #Model)

int main(int argc, char** argv) {
  return trajbench::codegen::WriteGeneratedHeader(
      argc, argv, "problems/generate_derivatives.cpp",
      {TRAJBENCH_BUILTIN_MODELS(TRAJBENCH_GENERATE)});
}
