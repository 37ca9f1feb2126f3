// A solver whose constructor throws: the exception must not cross the
// boundary, and the host must report the plugin and the message.
#include <stdexcept>

#include "trajbench/plugin.h"

namespace {

class ThrowingSolver final : public trajbench::SolverBase {
 public:
  static trajbench::PluginMeta Meta() {
    trajbench::PluginMeta m;
    m.name = "throwing-solver";
    m.version = "0.0";
    m.description = "throws from its constructor";
    return m;
  }
  explicit ThrowingSolver(const trajbench::Options&) {
    throw std::runtime_error("deliberate failure in the constructor");
  }

 protected:
  void DoSolve(trajbench::Nlp&, const trajbench::SolveSettings&,
               trajbench::SolveResult*) override {}
};

}  // namespace

TRAJBENCH_PLUGIN(ThrowingSolver);
