#include "host/provenance.h"

#include <elf.h>
#include <fmt/format.h>
#include <link.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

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

// The GNU build id of the main program: the linker's SHA-1 of its contents
// (-Wl,--build-id=sha1, which every executable linking the host gets from
// core/CMakeLists.txt), read from its loaded PT_NOTE segments, so that no
// byte of the file is read again. Empty if it has none.
std::string MainProgramBuildId() {
  std::string id;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) -> int {
        // The first object is the main program; the others are not asked.
        auto* out = static_cast<std::string*>(data);
        for (int i = 0; i < info->dlpi_phnum && out->empty(); ++i) {
          const ElfW(Phdr)& ph = info->dlpi_phdr[i];
          if (ph.p_type != PT_NOTE) continue;
          const char* p =
              reinterpret_cast<const char*>(info->dlpi_addr + ph.p_vaddr);
          const char* end = p + ph.p_memsz;
          // Notes: header, name and descriptor, each padded to 4 bytes.
          while (p + sizeof(ElfW(Nhdr)) <= end) {
            const auto* note = reinterpret_cast<const ElfW(Nhdr)*>(p);
            const char* name = p + sizeof(ElfW(Nhdr));
            const char* desc = name + ((note->n_namesz + 3) & ~3u);
            if (desc + note->n_descsz > end) break;
            if (note->n_type == NT_GNU_BUILD_ID && note->n_namesz == 4 &&
                std::memcmp(name, "GNU", 4) == 0) {
              for (uint32_t k = 0; k < note->n_descsz; ++k) {
                *out +=
                    fmt::format("{:02x}", static_cast<unsigned char>(desc[k]));
              }
              break;
            }
            p = desc + ((note->n_descsz + 3) & ~3u);
          }
        }
        return 1;
      },
      &id);
  return id;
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
  for (const std::string& v : ThreadVariables()) {
    // Already so (the runner pins its suite's count once, for every worker
    // it forks): the environment is left as it is.
    const char* now = std::getenv(v.c_str());
    if (now == nullptr || n != now) setenv(v.c_str(), n.c_str(), 1);
  }
}

nlohmann::json LinearAlgebra() {
  // The loader's own list of the objects it mapped (the executable, its
  // libraries and those dlopen added, each once), without reading and
  // parsing /proc/self/maps, which costs a run about 0.5 ms here.
  std::vector<std::string> loaded;
  dl_iterate_phdr(
      [](dl_phdr_info* info, size_t, void* data) {
        if (info->dlpi_name != nullptr && info->dlpi_name[0] != '\0') {
          static_cast<std::vector<std::string>*>(data)->push_back(
              info->dlpi_name);
        }
        return 0;
      },
      &loaded);
  std::set<std::string> blas, lapack;
  for (const std::string& path : loaded) {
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
  static const std::string id = [] {
    const std::string gnu = MainProgramBuildId();
    return gnu.empty() ? FileDigest("/proc/self/exe") : "gnu-" + gnu;
  }();
  return id;
}

double LoadAverage() {
  double load[1];
  return getloadavg(load, 1) == 1 ? load[0] : NAN;
}

}  // namespace trajbench::host
