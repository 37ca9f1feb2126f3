// The generated derivative code of codegen_models.h, for codegen_test.cpp
// (as problems/generate_derivatives.cpp for the built-in models).
#include "codegen_models.h"
#include "trajbench/codegen.h"

#define TRAJBENCH_GENERATE(Model)                                      \
  trajbench::codegen::GenerateWithDefaults<trajbench::testing::Model>( \
      "testing::" #Model)

int main(int argc, char** argv) {
  return trajbench::codegen::WriteGeneratedHeader(
      argc, argv, "tests/codegen/generate_test_derivatives.cpp",
      {TRAJBENCH_CODEGEN_TEST_MODELS(TRAJBENCH_GENERATE)});
}
