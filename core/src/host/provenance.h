// Where and with what a run was made: host, CPU, compiler, build tag, git
// revision of the source tree, trajbench version.
#ifndef TRAJBENCH_HOST_PROVENANCE_H_
#define TRAJBENCH_HOST_PROVENANCE_H_

#include <nlohmann/json.hpp>

namespace trajbench::host {

// Computed once per process (the git revision runs `git` once).
const nlohmann::json& Provenance();

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_PROVENANCE_H_
