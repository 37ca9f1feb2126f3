#include "host/provenance.h"

#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>

#include "host/loader.h"
#include "trajbench/plugin.h"
#include "trajbench_git_revision.h"

namespace trajbench::host {
namespace {

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) {
      auto colon = line.find(':');
      if (colon != std::string::npos) return line.substr(colon + 2);
    }
  }
  return "unknown";
}

}  // namespace

const nlohmann::json& Provenance() {
  static const nlohmann::json p = [] {
    nlohmann::json j;
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    j["host"] = host;
    j["cpu"] = CpuModel();
    j["cores"] = sysconf(_SC_NPROCESSORS_ONLN);
    j["compiler"] = std::string("g++ ") + __VERSION__;
    j["build_tag"] = TRAJBENCH_BUILD_TAG;
    j["trajbench_version"] = TRAJBENCH_VERSION;
    j["abi_version"] = TRAJBENCH_ABI_VERSION;
    j["host_build"] = HostBuildId();
    // Fixed when the sources were built (cmake/GitRevision.cmake), never
    // the state of a checkout at run time.
    j["git_revision"] = TRAJBENCH_GIT_REVISION;
    std::time_t now = std::time(nullptr);
    char stamp[64];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    j["started"] = stamp;
    return j;
  }();
  return p;
}

const std::vector<std::string>& ThreadVariables() {
  static const std::vector<std::string> v = {
      "OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS",
      "BLIS_NUM_THREADS", "GOTO_NUM_THREADS"};
  return v;
}

void PinLinearAlgebraThreads(int threads) {
  const std::string n = std::to_string(threads < 1 ? 1 : threads);
  for (const std::string& v : ThreadVariables())
    setenv(v.c_str(), n.c_str(), 1);
}

nlohmann::json LinearAlgebra() {
  // /proc/self/maps lists every file the loader mapped; a library appears
  // once per segment, so collect the distinct resolved paths.
  std::set<std::string> blas, lapack;
  std::ifstream maps("/proc/self/maps");
  std::string line;
  while (std::getline(maps, line)) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    const std::string name = std::filesystem::path(path).filename().string();
    const bool is_blas = name.find("blas") != std::string::npos ||
                         name.find("libmkl") != std::string::npos ||
                         name.find("libblis") != std::string::npos;
    const bool is_lapack = name.find("lapack") != std::string::npos;
    if (!is_blas && !is_lapack) continue;
    std::error_code ec;
    std::string real = std::filesystem::canonical(path, ec).string();
    if (ec) real = path;
    (is_lapack ? lapack : blas).insert(real);
  }
  nlohmann::json threads = nlohmann::json::object();
  for (const std::string& v : ThreadVariables()) {
    const char* value = std::getenv(v.c_str());
    threads[v] = value == nullptr ? nlohmann::json(nullptr) : value;
  }
  return {{"blas", blas}, {"lapack", lapack}, {"threads", threads}};
}

const std::string& HostBuildId() {
  static const std::string id = FileDigest("/proc/self/exe");
  return id;
}

double LoadAverage() {
  double load[1];
  return getloadavg(load, 1) == 1 ? load[0] : NAN;
}

}  // namespace trajbench::host
