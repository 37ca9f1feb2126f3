#include "host/loader.h"

#include <dlfcn.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <sstream>
#include <vector>

#include "host/isolate.h"

namespace trajbench::host {

class Library {
 public:
  explicit Library(void* handle) : handle_(handle) {}
  ~Library() {
    if (handle_ != nullptr) dlclose(handle_);
  }
  Library(const Library&) = delete;
  Library& operator=(const Library&) = delete;
  void* handle() const { return handle_; }

 private:
  void* handle_;
};

namespace {

std::vector<std::string> Split(std::string_view s, char sep) {
  std::vector<std::string> out;
  while (!s.empty()) {
    const size_t end = std::min(s.find(sep), s.size());
    if (end > 0) out.emplace_back(s.substr(0, end));
    s.remove_prefix(std::min(end + 1, s.size()));
  }
  return out;
}

OptionSpec FromC(const TrajbenchOptionSpecC& c) {
  OptionSpec s;
  s.name = c.name ? c.name : "";
  s.type = OptionTypeFromName(c.type ? c.type : "string");
  s.default_value = c.default_value ? c.default_value : "";
  s.description = c.description ? c.description : "";
  if (c.choices != nullptr) s.choices = Split(c.choices, '|');
  s.minimum = c.minimum;
  s.maximum = c.maximum;
  s.minimum_open = (c.range_flags & 1u) != 0;
  s.maximum_open = (c.range_flags & 2u) != 0;
  return s;
}

std::string Str(const char* s) { return s ? s : ""; }

// JSON has no infinities: a free side of an option's interval is null.
nlohmann::json RangeToJson(const OptionSpec& o) {
  auto bound = [](double b) {
    return std::isfinite(b) ? nlohmann::json(b) : nlohmann::json(nullptr);
  };
  return {{"minimum", bound(o.minimum)},
          {"maximum", bound(o.maximum)},
          {"minimum_open", o.minimum_open},
          {"maximum_open", o.maximum_open}};
}

void RangeFromJson(const nlohmann::json& j, OptionSpec* o) {
  const double inf = std::numeric_limits<double>::infinity();
  o->minimum = j.at("minimum").is_null() ? -inf : j.at("minimum").get<double>();
  o->maximum = j.at("maximum").is_null() ? inf : j.at("maximum").get<double>();
  o->minimum_open = j.at("minimum_open").get<bool>();
  o->maximum_open = j.at("maximum_open").get<bool>();
}

}  // namespace

namespace {

constexpr uint64_t kFnvOffset = 14695981039346656037ull;

// 64-bit FNV-1a (Fowler, Noll and Vo), continued over `n` more bytes.
uint64_t Fnv1a(uint64_t h, const unsigned char* p, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

}  // namespace

std::string Fnv1aHex(const std::string& data) {
  return fmt::format(
      "{:016x}",
      Fnv1a(kFnvOffset, reinterpret_cast<const unsigned char*>(data.data()),
            data.size()));
}

std::string FileDigest(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  // In blocks: no copy of the whole file, no per-byte stream calls.
  uint64_t h = kFnvOffset;
  std::vector<char> block(1 << 16);
  while (in) {
    in.read(block.data(), static_cast<std::streamsize>(block.size()));
    h = Fnv1a(h, reinterpret_cast<const unsigned char*>(block.data()),
              static_cast<size_t>(in.gcount()));
  }
  return fmt::format("{:016x}", h);
}

std::string FileSignature(const std::string& path) {
  struct stat s {};
  if (stat(path.c_str(), &s) != 0) return "";
  return fmt::format("{}:{}:{}:{}.{:09}", s.st_dev, s.st_ino, s.st_size,
                     s.st_mtim.tv_sec, s.st_mtim.tv_nsec);
}

std::string ExecutableDirectory() {
  std::error_code ec;
  auto p = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) return ".";
  return p.parent_path().string();
}

std::string DiscoveryCacheFile() {
  std::string dir;
  if (const char* d = std::getenv("TRAJBENCH_CACHE_DIR")) {
    if (*d == '\0') return "";
    dir = d;
  } else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) {
    dir = std::string(x) + "/trajbench";
  } else if (const char* h = std::getenv("HOME"); h && *h) {
    dir = std::string(h) + "/.cache/trajbench";
  } else {
    return "";
  }
  // One file per executable: a build tree's binary and an installed one
  // describe their libraries differently and would overwrite each other.
  std::error_code ec;
  const std::string exe =
      std::filesystem::read_symlink("/proc/self/exe", ec).string();
  return dir + "/plugins-" + Fnv1aHex(exe) + ".json";
}

struct Registry::Cache {
  std::string file;
  bool refresh = false;
  std::string host;  // HostKey() of this process.
  nlohmann::json libraries = nlohmann::json::object();  // Path -> entry.
  bool changed = false;  // An entry not yet written.
  bool batch = false;    // LoadAll is under way: write at its end.
};

namespace {

// What a cached description depends on besides the library: the interfaces
// (ABI version, build tag) and the host's own code, which reads the
// descriptor (its executable file's signature).
std::string HostKey() {
  return fmt::format("abi {}; {}; {}", TRAJBENCH_ABI_VERSION,
                     TRAJBENCH_BUILD_TAG, FileSignature("/proc/self/exe"));
}

}  // namespace

void Registry::UseDiscoveryCache(const std::string& file, bool refresh) {
  cache_.reset();
  if (file.empty() || loading_ != Loading::kIsolated) return;
  auto cache = std::make_shared<Cache>();
  cache->file = file;
  cache->refresh = refresh;
  cache->host = HostKey();
  if (std::ifstream in(file, std::ios::binary); in) {
    // Parsed from memory: nlohmann's stream adapter reads byte by byte.
    std::ostringstream text;
    text << in.rdbuf();
    const nlohmann::json j = nlohmann::json::parse(text.str(), nullptr, false);
    if (j.is_object() && j.contains("host") && j["host"] == cache->host &&
        j.contains("libraries") && j["libraries"].is_object()) {
      cache->libraries = j["libraries"];
    }
  }
  cache_ = std::move(cache);
}

void Registry::CacheDescription(const std::string& path,
                                const nlohmann::json& plugins) {
  const std::string signature =
      plugins.at(0).at("file_signature").get<std::string>();
  if (signature.empty()) return;
  cache_->libraries[path] = {{"signature", signature}, {"plugins", plugins}};
  cache_->changed = true;
  if (!cache_->batch) WriteCache();
}

void Registry::WriteCache() {
  if (cache_ == nullptr || !cache_->changed) return;
  cache_->changed = false;
  // Written whole to a file of this process, then renamed over the cache:
  // concurrent commands never read a partial file (the last one's entries
  // win; what it lacks is read again next time).
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(fs::path(cache_->file).parent_path(), ec);
  const std::string tmp = cache_->file + ".tmp." + std::to_string(getpid());
  {
    std::ofstream out(tmp);
    out << nlohmann::json{{"host", cache_->host},
                          {"libraries", cache_->libraries}}
               .dump();
    if (!out) {
      out.close();
      fs::remove(tmp, ec);
      return;
    }
  }
  fs::rename(tmp, cache_->file, ec);
  if (ec) fs::remove(tmp, ec);
}

std::vector<std::string> Registry::SearchPath(
    const std::vector<std::string>& plugin_dirs) {
  std::vector<std::string> dirs = plugin_dirs;
  if (const char* env = std::getenv("TRAJBENCH_PLUGIN_PATH")) {
    for (const std::string& d : Split(env, ':')) dirs.push_back(d);
  }
  dirs.push_back((std::filesystem::path(ExecutableDirectory()).parent_path() /
                  "lib" / "trajbench" / "plugins")
                     .string());
  return dirs;
}

void Registry::LoadAll(const std::vector<std::string>& plugin_dirs) {
  // The cache file is written once, after every library (it had been
  // rewritten whole for each library read afresh: 13 times on a cold cache).
  if (cache_ != nullptr) cache_->batch = true;
  for (const std::string& dir : SearchPath(plugin_dirs)) {
    searched_.push_back(dir);
    // Only a missing directory that the user named is worth a failure line.
    if (!LoadDirectory(dir) && std::find(plugin_dirs.begin(), plugin_dirs.end(),
                                         dir) != plugin_dirs.end()) {
      failures_.push_back({dir, "not a directory"});
    }
  }
  if (cache_ != nullptr) {
    cache_->batch = false;
    WriteCache();
  }
}

bool Registry::LoadDirectory(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  std::vector<std::string> files;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".so") {
      files.push_back(fs::weakly_canonical(e.path(), ec).string());
    }
  }
  std::sort(files.begin(), files.end());
  for (const std::string& f : files) LoadLibrary(f);
  return true;
}

nlohmann::json PluginRecord::ToJson() const {
  nlohmann::json opts = nlohmann::json::array();
  for (const OptionSpec& o : options) {
    opts.push_back({{"name", o.name},
                    {"type", std::string(OptionTypeName(o.type))},
                    {"default", o.default_value},
                    {"description", o.description},
                    {"choices", o.choices},
                    {"range", RangeToJson(o)}});
  }
  return {{"kind", static_cast<int>(kind)},
          {"name", name},
          {"version", version},
          {"backend_version", backend_version},
          {"description", description},
          {"capabilities", capabilities},
          {"max_variables", max_variables},
          {"options", opts},
          {"accepts_extra_options", accepts_extra_options},
          {"path", path},
          {"build_id", build_id},
          {"file_signature", file_signature},
          {"build_tag", build_tag}};
}

nlohmann::json PluginRecord::Identity() const {
  return {{"name", name},
          {"version", version},
          {"backend_version", backend_version},
          {"path", path},
          {"build_id", build_id},
          {"file_signature", file_signature},
          {"build_tag", build_tag}};
}

bool BuildTagsCompatible(const std::string& plugin, const std::string& host) {
  auto layout = [](const std::string& tag) {
    std::vector<std::string> parts = Split(tag, ';');
    std::erase_if(parts, [](const std::string& p) {
      return p == "ndebug" || p == "debug";
    });
    return parts;
  };
  return layout(plugin) == layout(host);
}

PluginRecord PluginRecord::FromJson(const nlohmann::json& j) {
  PluginRecord r;
  r.kind = static_cast<PluginKind>(j.at("kind").get<int>());
  r.name = j.at("name").get<std::string>();
  r.version = j.at("version").get<std::string>();
  r.backend_version = j.at("backend_version").get<std::string>();
  r.description = j.at("description").get<std::string>();
  r.capabilities = j.at("capabilities").get<uint64_t>();
  r.max_variables = j.at("max_variables").get<int64_t>();
  for (const auto& o : j.at("options")) {
    OptionSpec s;
    s.name = o.at("name").get<std::string>();
    s.type = OptionTypeFromName(o.at("type").get<std::string>());
    s.default_value = o.at("default").get<std::string>();
    s.description = o.at("description").get<std::string>();
    s.choices = o.at("choices").get<std::vector<std::string>>();
    RangeFromJson(o.at("range"), &s);
    r.options.push_back(std::move(s));
  }
  r.accepts_extra_options = j.at("accepts_extra_options").get<bool>();
  r.path = j.at("path").get<std::string>();
  r.build_id = j.at("build_id").get<std::string>();
  r.file_signature = j.at("file_signature").get<std::string>();
  r.build_tag = j.at("build_tag").get<std::string>();
  return r;
}

void Registry::LoadLibrary(const std::string& path, const KnownBuild* known) {
  if (loading_ == Loading::kInProcess) return LoadInProcess(path, known);
  if (cache_ != nullptr && !cache_->refresh) {
    auto hit = cache_->libraries.find(path);
    const std::string signature = FileSignature(path);
    if (hit != cache_->libraries.end() && !signature.empty()) {
      try {
        if (hit->at("signature").get<std::string>() == signature) {
          std::vector<PluginRecord> records;
          for (const auto& r : hit->at("plugins")) {
            records.push_back(PluginRecord::FromJson(r));
            if (records.back().path != path) throw std::runtime_error(path);
          }
          for (PluginRecord& r : records) Add(std::move(r));
          return;
        }
      } catch (const std::exception&) {
        // A malformed entry: the library is read below, and the entry
        // replaced.
      }
    }
  }
  nlohmann::json described;
  try {
    described = RunIsolated(
        [&] {
          Registry local;
          local.LoadInProcess(path, known);
          nlohmann::json d = {{"plugins", nlohmann::json::array()},
                              {"failures", nlohmann::json::array()}};
          for (const PluginRecord& r : local.plugins_) {
            d["plugins"].push_back(r.ToJson());
          }
          for (const LoadFailure& f : local.failures_) {
            d["failures"].push_back({{"path", f.path}, {"reason", f.reason}});
          }
          return d;
        },
        IsolationTimeout());
    for (const auto& f : described.at("failures")) {
      failures_.push_back(
          {f.at("path").get<std::string>(), f.at("reason").get<std::string>()});
    }
    for (const auto& r : described.at("plugins"))
      Add(PluginRecord::FromJson(r));
    if (cache_ != nullptr && described.at("failures").empty() &&
        !described.at("plugins").empty()) {
      CacheDescription(path, described.at("plugins"));
    }
  } catch (const std::exception& e) {
    failures_.push_back(
        {path, std::string("at load or in its entry point, the library ") +
                   e.what()});
  }
}

void Registry::Add(PluginRecord r) {
  if (const PluginRecord* first = Find(r.kind, r.name)) {
    failures_.push_back({r.path, std::string(PluginKindName(r.kind)) + " '" +
                                     r.name + "' is shadowed by the one in " +
                                     first->path});
    return;
  }
  plugins_.push_back(std::move(r));
}

const TrajbenchPluginEntryC& Registry::Entry(const PluginRecord& plugin,
                                             std::shared_ptr<Library>* keep) {
  if (plugin.entry != nullptr) {
    *keep = plugin.library;
    return *plugin.entry;
  }
  // Libraries loaded on first use, one registry per file, kept until exit.
  static std::map<std::string, Registry> loaded;
  auto [it, fresh] = loaded.try_emplace(plugin.path);
  if (fresh) {
    const KnownBuild known{plugin.file_signature, plugin.build_id};
    it->second.LoadInProcess(plugin.path, &known);
  }
  const PluginRecord* here = it->second.Find(plugin.kind, plugin.name);
  if (here == nullptr || here->path != plugin.path) {
    std::string why = "it declares no such plugin";
    for (const LoadFailure& f : it->second.failures_) why = f.reason;
    throw PluginError(fmt::format("{} '{}' ({}) cannot be loaded: {}",
                                  PluginKindName(plugin.kind), plugin.name,
                                  plugin.path, why));
  }
  if (here->build_id != plugin.build_id) {
    throw PluginError(fmt::format(
        "{} '{}': {} changed since it was read (build {} then, {} now)",
        PluginKindName(plugin.kind), plugin.name, plugin.path, plugin.build_id,
        here->build_id));
  }
  *keep = here->library;
  return *here->entry;
}

void Registry::LoadInProcess(const std::string& path, const KnownBuild* known) {
  dlerror();
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  if (handle == nullptr) {
    const char* e = dlerror();
    failures_.push_back({path, std::string("dlopen failed: ") + Str(e)});
    return;
  }
  auto library = std::make_shared<Library>(handle);
  dlerror();
  void* symbol = dlsym(handle, TRAJBENCH_ENTRY_POINT_NAME);
  if (symbol == nullptr) {
    failures_.push_back(
        {path,
         "not a trajbench plugin: no entry point '" TRAJBENCH_ENTRY_POINT_NAME
         "'"});
    return;
  }
  auto entry_point = reinterpret_cast<TrajbenchEntryPoint>(symbol);
  const TrajbenchLibraryDescriptor* d = entry_point();
  if (d == nullptr) {
    failures_.push_back({path, "the entry point returned no descriptor"});
    return;
  }
  // Version and build tag first: nothing else of an incompatible library is
  // read or called.
  if (d->abi_version != TRAJBENCH_ABI_VERSION) {
    failures_.push_back({path, "ABI version mismatch: plugin has " +
                                   std::to_string(d->abi_version) +
                                   ", host expects " +
                                   std::to_string(TRAJBENCH_ABI_VERSION) +
                                   " (rebuild the plugin against this SDK)"});
    return;
  }
  const std::string tag = Str(d->build_tag);
  if (!BuildTagsCompatible(tag, TRAJBENCH_BUILD_TAG)) {
    failures_.push_back({path, "build tag mismatch: plugin built as '" + tag +
                                   "', host is '" TRAJBENCH_BUILD_TAG "'"});
    return;
  }
  if (d->error != nullptr) {
    failures_.push_back({path, Str(d->error)});
    return;
  }
  if (d->num_entries == 0) {
    failures_.push_back({path, "the library declares no plugins"});
    return;
  }
  // The build's identity: two builds of one plugin differ in their bytes
  // even where they share a name and a version. Hashing costs milliseconds
  // per megabyte: a worker takes the runner's id of an unchanged file.
  const std::string signature = FileSignature(path);
  const std::string build_id =
      known != nullptr && !signature.empty() && known->signature == signature
          ? known->build_id
          : FileDigest(path);
  for (uint32_t i = 0; i < d->num_entries; ++i) {
    const TrajbenchPluginEntryC& e = d->entries[i];
    PluginRecord r;
    r.build_id = build_id;
    r.file_signature = signature;
    r.build_tag = tag;
    r.kind = static_cast<PluginKind>(e.kind);
    r.name = Str(e.name);
    r.version = Str(e.version);
    r.backend_version = Str(e.backend_version);
    r.description = Str(e.description);
    r.capabilities = e.capabilities;
    r.max_variables = e.max_variables;
    try {
      for (uint32_t k = 0; k < e.num_options; ++k)
        r.options.push_back(FromC(e.options[k]));
    } catch (const std::exception& ex) {
      failures_.push_back({path, "plugin '" + r.name + "': " + ex.what()});
      continue;
    }
    r.accepts_extra_options = e.validate_extra_option != nullptr;
    r.path = path;
    r.library = library;
    r.entry = &e;
    if (r.kind < PluginKind::kProblem || r.kind > PluginKind::kInitializer ||
        e.create == nullptr || e.destroy == nullptr) {
      failures_.push_back(
          {path, "plugin '" + r.name + "' has an invalid entry"});
      continue;
    }
    Add(std::move(r));
  }
}

const PluginRecord* Registry::Find(PluginKind kind,
                                   const std::string& name) const {
  for (const PluginRecord& r : plugins_) {
    if (r.kind == kind && r.name == name) return &r;
  }
  return nullptr;
}

const PluginRecord& Registry::Require(PluginKind kind,
                                      const std::string& name) const {
  if (const PluginRecord* r = Find(kind, name)) return *r;
  std::string known;
  for (const PluginRecord& r : plugins_) {
    if (r.kind == kind) known += (known.empty() ? "" : ", ") + r.name;
  }
  // A library that failed to load declares nothing, so the wanted plugin
  // may be in one of them: name each with its reason.
  std::string failed;
  for (const LoadFailure& f : failures_) {
    failed += "\n  " + f.path + ": " + f.reason;
  }
  throw UsageError(
      "unknown " + std::string(PluginKindName(kind)) + " '" + name +
      "' (known: " + (known.empty() ? "none" : known) + ")" +
      (failed.empty() ? ""
                      : "; these libraries failed to load, it may be in "
                        "one of them:" +
                            failed));
}

Options Registry::ResolveOptions(const PluginRecord& plugin,
                                 const OptionList& overrides) {
  Options resolved;
  try {
    resolved = Options::Resolve(plugin.options, overrides,
                                plugin.accepts_extra_options);
  } catch (const OptionError& e) {
    throw UsageError(std::string(PluginKindName(plugin.kind)) + " '" +
                     plugin.name + "': " + e.what());
  }
  std::shared_ptr<Library> keep;
  for (const auto& [key, value] : resolved.extras()) {
    const TrajbenchPluginEntryC& entry = Entry(plugin, &keep);
    char error[1024] = {0};
    if (entry.validate_extra_option(key.c_str(), value.c_str(), error,
                                    sizeof error) != 0) {
      throw UsageError(std::string(PluginKindName(plugin.kind)) + " '" +
                       plugin.name + "': " + error);
    }
  }
  return resolved;
}

void* Registry::CreateRaw(const PluginRecord& plugin,
                          const TrajbenchPluginEntryC& entry,
                          const OptionList& overrides) {
  ResolveOptions(plugin, overrides);
  std::vector<const char*> keys, values;
  for (const auto& [k, v] : overrides) {
    keys.push_back(k.c_str());
    values.push_back(v.c_str());
  }
  void* object = nullptr;
  char error[4096] = {0};
  int32_t rc = entry.create(keys.data(), values.data(), keys.size(), &object,
                            error, sizeof error);
  if (rc != 0 || object == nullptr) {
    throw PluginError(std::string(PluginKindName(plugin.kind)) + " '" +
                      plugin.name + "' (" + plugin.path +
                      ") failed to create an instance: " +
                      (error[0] ? error : "no reason given"));
  }
  return object;
}

}  // namespace trajbench::host
