// Libraries that misbehave before they describe themselves, for the loader's
// isolation tests: LOAD_FAULT is 1 (a crash in a static constructor, at
// dlopen), 2 (exit(0) in the entry point) or 3 (the entry point never
// returns).
#include <signal.h>
#include <unistd.h>

#include <cstdlib>

#include "trajbench/plugin.h"

#if LOAD_FAULT == 1
namespace {
const int kCrash = (raise(SIGSEGV), 0);
}  // namespace
#endif

extern "C" __attribute__((visibility("default")))
const TrajbenchLibraryDescriptor*
trajbench_plugin_descriptor(void) {
#if LOAD_FAULT == 2
  std::exit(0);
#elif LOAD_FAULT == 3
  while (true) pause();
#endif
  return nullptr;
}
