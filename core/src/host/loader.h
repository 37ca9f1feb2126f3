// Finds, checks and loads plugin libraries, and creates plugin instances.
//
// Search order (README.md, "The command"): every --plugin-dir given, then each
// entry of TRAJBENCH_PLUGIN_PATH (colon-separated), then
// <directory of the executable>/../lib/trajbench/plugins. Every file named
// *.so in those directories is tried. A library is loaded with
// RTLD_NOW | RTLD_LOCAL; its ABI version and build tag are checked before
// anything else of it is read or called. Every failure is kept with the path
// and the reason; loading goes on with the next file.
//
// Loading::kIsolated reads each library in a child process of its own
// (host/isolate.h): a library that crashes, hangs or exits at load or in its
// entry point is a failure with that reason, and this process never runs its
// code. Such records carry no handle; Create and ResolveOptions load the
// record's library into this process on first use (checked to be the file
// described). Loading::kInProcess (the worker) loads directly.
//
// The discovery cache (UseDiscoveryCache, isolated loading only): what a
// child read of a library, kept in a file under the library's path, valid
// while the library's FileSignature and the host (its ABI version, build tag
// and executable file) are unchanged. A library found there is not read at
// all (no child, no dlopen, no hash): a command then loads only the
// libraries of the plugins it creates, on first use. Only libraries read
// without a failure are kept, so a failure is always found afresh. The
// cache is an optimization: a file that cannot be read or written is
// ignored.
//
// Libraries stay loaded while the registry or any instance made from them
// lives (libraries loaded on first use: until the process exits). Not
// thread-safe; instances are as thread-safe as their plugin says.
#ifndef TRAJBENCH_HOST_LOADER_H_
#define TRAJBENCH_HOST_LOADER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "trajbench/plugin.h"

namespace trajbench::host {

// A request the user got wrong: unknown plugin, unknown option, malformed
// value, bad grid. The command exits with code 2.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A plugin that failed to do what it must (its factory failed).
class PluginError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class Library;  // A dlopen handle.

struct PluginRecord {
  PluginKind kind = PluginKind::kProblem;
  std::string name;
  std::string version;
  std::string backend_version;
  std::string description;
  uint64_t capabilities = 0;
  int64_t max_variables = 0;
  std::vector<OptionSpec> options;
  bool accepts_extra_options = false;
  std::string path;  // The library file.
  // 16 hex digits: FNV-1a of the library file's bytes (FileDigest).
  std::string build_id;
  // FileSignature of the library when it was loaded.
  std::string file_signature;
  // TRAJBENCH_BUILD_TAG as the library was built: equal to the host's but
  // perhaps for NDEBUG (see BuildTagsCompatible).
  std::string build_tag;
  // Null for a record read by a child process (Loading::kIsolated).
  std::shared_ptr<Library> library;
  const TrajbenchPluginEntryC* entry = nullptr;

  // Everything but the handles; FromJson(ToJson()) round-trips.
  nlohmann::json ToJson() const;
  // What identifies the build in a result's provenance: name, version,
  // backend_version, path, build_id, build_tag.
  nlohmann::json Identity() const;
  static PluginRecord FromJson(const nlohmann::json& j);
};

// Whether a library built with build tag `plugin` can be loaded into a host
// built with `host`: the tags must be equal but for their NDEBUG element.
// NDEBUG changes no layout of what crosses the boundary (assertions only:
// the standard library's and Eigen's containers are the same with and
// without it; libstdc++'s debug mode, which changes them, is a separate
// element of the tag), so a Debug plugin runs in a Release host.
bool BuildTagsCompatible(const std::string& plugin, const std::string& host);

struct LoadFailure {
  std::string path;
  std::string reason;
};

// An instance of a plugin: destroyed by its entry's destroy function, and
// keeps its library loaded.
template <class Interface>
using Instance = std::unique_ptr<Interface, std::function<void(Interface*)>>;

// Overrides for one plugin, in the order given.
using OptionList = std::vector<std::pair<std::string, std::string>>;

enum class Loading { kInProcess, kIsolated };

class Registry {
 public:
  explicit Registry(Loading loading = Loading::kInProcess)
      : loading_(loading) {}

  // The directories to search, in order, for the given --plugin-dir values.
  static std::vector<std::string> SearchPath(
      const std::vector<std::string>& plugin_dirs);

  // Loads every *.so in every directory of SearchPath(plugin_dirs).
  void LoadAll(const std::vector<std::string>& plugin_dirs);
  // Loads every *.so in one directory, in name order. Returns false (and
  // records nothing) if it is not a directory.
  bool LoadDirectory(const std::string& dir);
  // A build id already computed for a library (by the runner's discovery),
  // valid while the file's FileSignature is `signature`.
  struct KnownBuild {
    std::string signature;
    std::string build_id;
  };
  // Loads one library; failures are recorded, never thrown. With `known`
  // whose signature matches the file's, its build id is taken instead of
  // hashing the file again (a worker, once per run).
  void LoadLibrary(const std::string& path, const KnownBuild* known = nullptr);

  // Takes descriptions from, and adds them to, the cache `file` (see above;
  // DiscoveryCacheFile() for the default). With refresh, every library is
  // read afresh and its entry replaced (`trajbench plugins`). An empty file
  // name: no cache.
  void UseDiscoveryCache(const std::string& file, bool refresh);

  const std::vector<PluginRecord>& plugins() const { return plugins_; }
  const std::vector<LoadFailure>& failures() const { return failures_; }
  const std::vector<std::string>& searched() const { return searched_; }

  const PluginRecord* Find(PluginKind kind, const std::string& name) const;
  // Throws UsageError naming the known plugins of that kind.
  const PluginRecord& Require(PluginKind kind, const std::string& name) const;

  // Checks overrides against the plugin's declared options (and its own
  // validator for undeclared keys) and returns every option with its value,
  // defaults included. Throws UsageError naming plugin, key and value.
  static Options ResolveOptions(const PluginRecord& plugin,
                                const OptionList& overrides);

  // Creates an instance; throws UsageError for bad options and PluginError
  // if the plugin's factory fails (with its message).
  template <class Interface>
  static Instance<Interface> Create(const PluginRecord& plugin,
                                    const OptionList& overrides) {
    std::shared_ptr<Library> keep;
    const TrajbenchPluginEntryC& entry = Entry(plugin, &keep);
    void* object = CreateRaw(plugin, entry, overrides);
    auto destroy = entry.destroy;
    return Instance<Interface>(
        static_cast<Interface*>(object),
        [keep, destroy](Interface* p) { destroy(static_cast<void*>(p)); });
  }

 private:
  // The record's entry, loading its library into this process first if the
  // record was read by a child; `keep` holds the library. Throws
  // PluginError if it cannot be loaded or is no longer the file described.
  static const TrajbenchPluginEntryC& Entry(const PluginRecord& plugin,
                                            std::shared_ptr<Library>* keep);
  static void* CreateRaw(const PluginRecord& plugin,
                         const TrajbenchPluginEntryC& entry,
                         const OptionList& overrides);
  // Reads a library in this process.
  void LoadInProcess(const std::string& path, const KnownBuild* known);
  // Keeps a record unless another of its kind and name came first.
  void Add(PluginRecord record);

  struct Cache;
  // Keeps the cache's entry for `path` from a child's description, and
  // writes the cache file unless LoadAll is under way (it writes once, at
  // its end).
  void CacheDescription(const std::string& path, const nlohmann::json& plugins);
  // Writes the cache file if an entry changed since it was read or written.
  void WriteCache();

  Loading loading_;
  std::shared_ptr<Cache> cache_;  // Null: none.
  std::vector<PluginRecord> plugins_;
  std::vector<LoadFailure> failures_;
  std::vector<std::string> searched_;
};

// The directory of the running executable.
std::string ExecutableDirectory();

// The default discovery cache: plugins-<id of the executable's path>.json in
// TRAJBENCH_CACHE_DIR, else $XDG_CACHE_HOME/trajbench, else
// $HOME/.cache/trajbench. Empty (no cache) where TRAJBENCH_CACHE_DIR is set
// but empty, or none of them is set.
std::string DiscoveryCacheFile();

// 64-bit FNV-1a as 16 hex digits.
std::string Fnv1aHex(const std::string& data);
// Fnv1aHex of a file's bytes, or empty if it cannot be read.
std::string FileDigest(const std::string& path);
// What stat says of a file (device, inode, size, modification time in ns),
// as text; empty if it cannot be read. A rebuilt library has another.
std::string FileSignature(const std::string& path);

}  // namespace trajbench::host

#endif  // TRAJBENCH_HOST_LOADER_H_
