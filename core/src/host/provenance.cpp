#include "host/provenance.h"

#include <unistd.h>

#include <array>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <string>

#include "trajbench/plugin.h"

namespace trajbench::host {
namespace {

std::string Command(const std::string& cmd) {
  std::string out;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return out;
  std::array<char, 256> buf;
  while (fgets(buf.data(), buf.size(), p) != nullptr) out += buf.data();
  pclose(p);
  while (!out.empty() && (out.back() == '\n' || out.back() == ' '))
    out.pop_back();
  return out;
}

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
    std::string rev =
        Command("git -C '" TRAJBENCH_SOURCE_DIR
                "' describe --always --dirty --abbrev=12 2>/dev/null");
    j["git_revision"] = rev.empty() ? "unknown" : rev;
    std::time_t now = std::time(nullptr);
    char stamp[64];
    std::strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", std::gmtime(&now));
    j["started"] = stamp;
    return j;
  }();
  return p;
}

}  // namespace trajbench::host
