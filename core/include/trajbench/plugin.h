// The plugin boundary.
//
// A plugin library exports exactly one symbol, the C function
//
//   const TrajbenchLibraryDescriptor* trajbench_plugin_descriptor(void);
//
// which returns a descriptor in C layout. Its first two fields, the ABI
// version and the build tag, keep their place in every ABI version, so the
// host can check them before it reads or calls anything else. The build tag
// names what makes C++ objects layout-compatible across the boundary
// (compiler and version, standard library ABI and debug mode, Eigen
// version, language standard) and NDEBUG; host and plugin must agree on
// all but NDEBUG (which changes assertions, not layouts: a Debug plugin
// loads into a Release host, and its tag is recorded), because the
// interfaces (Problem, Nlp, Transcription, Solver, Initializer) are abstract
// C++ classes whose noexcept methods take plain data and whose descriptive
// structs hold standard containers.
//
// Nothing throws across the boundary: `create` catches every exception and
// returns its message; every interface method is noexcept; the SDK base
// classes (TranscriptionBase, SolverBase, InitializerBase, OcpProblem) turn
// exceptions in author code into statuses. An object is destroyed by the
// `destroy` function of the entry that created it (sub-objects such as NLPs
// through their virtual destructors, which run in the creating library); the
// host keeps the library loaded while any of its objects lives.
//
// Authors write an ordinary class per plugin, with
//   static trajbench::PluginMeta Meta();
//   explicit Class(const trajbench::Options& options);
// and one line per library:
//   TRAJBENCH_PLUGIN(Class);  or  TRAJBENCH_PLUGIN(ClassA, ClassB, ...);
// Registration happens when the host calls the entry point, never from
// static constructors.
#ifndef TRAJBENCH_PLUGIN_H_
#define TRAJBENCH_PLUGIN_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <deque>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "trajbench/initializer.h"
#include "trajbench/options.h"
#include "trajbench/plugin_meta.h"
#include "trajbench/problem.h"
#include "trajbench/solver.h"
#include "trajbench/transcription.h"

// Bumped whenever any interface of the SDK changes incompatibly.
#define TRAJBENCH_ABI_VERSION 10u
#define TRAJBENCH_ENTRY_POINT_NAME "trajbench_plugin_descriptor"

#define TRAJBENCH_STR_IMPL(x) #x
#define TRAJBENCH_STR(x) TRAJBENCH_STR_IMPL(x)
#if defined(__clang__)
#define TRAJBENCH_COMPILER_TAG "clang-" __clang_version__
#elif defined(__GNUC__)
#define TRAJBENCH_COMPILER_TAG \
  "gcc-" TRAJBENCH_STR(__GNUC__) "." TRAJBENCH_STR(__GNUC_MINOR__)
#else
#define TRAJBENCH_COMPILER_TAG "unknown-compiler"
#endif
#if defined(_GLIBCXX_USE_CXX11_ABI) && defined(_GLIBCXX_DEBUG)
// libstdc++'s debug mode changes the containers' layout.
#define TRAJBENCH_STDLIB_TAG \
  "libstdc++-cxx11abi" TRAJBENCH_STR(_GLIBCXX_USE_CXX11_ABI) "-debugmode"
#elif defined(_GLIBCXX_USE_CXX11_ABI)
#define TRAJBENCH_STDLIB_TAG \
  "libstdc++-cxx11abi" TRAJBENCH_STR(_GLIBCXX_USE_CXX11_ABI)
#elif defined(_LIBCPP_VERSION)
#define TRAJBENCH_STDLIB_TAG "libc++-" TRAJBENCH_STR(_LIBCPP_VERSION)
#else
#define TRAJBENCH_STDLIB_TAG "unknown-stdlib"
#endif
#if defined(NDEBUG)
#define TRAJBENCH_NDEBUG_TAG "ndebug"
#else
#define TRAJBENCH_NDEBUG_TAG "debug"
#endif
// The Eigen the plugin is compiled with, e.g. "3.4.0": in the build tag,
// and for plugins whose backend is Eigen, their backend_version.
#define TRAJBENCH_EIGEN_VERSION      \
  TRAJBENCH_STR(EIGEN_WORLD_VERSION) \
  "." TRAJBENCH_STR(EIGEN_MAJOR_VERSION) "." TRAJBENCH_STR(EIGEN_MINOR_VERSION)
// E.g. "gcc-12.2;libstdc++-cxx11abi1;eigen-3.4.0;ndebug;cxx202002".
#define TRAJBENCH_BUILD_TAG                                  \
  TRAJBENCH_COMPILER_TAG                                     \
  ";" TRAJBENCH_STDLIB_TAG ";eigen-" TRAJBENCH_EIGEN_VERSION \
  ";" TRAJBENCH_NDEBUG_TAG ";cxx" TRAJBENCH_STR(__cplusplus)

extern "C" {

typedef struct TrajbenchOptionSpecC {
  const char* name;
  const char* type;  // "bool", "int", "double" or "string".
  const char* default_value;
  const char* description;
  const char* choices;   // '|'-separated allowed values, or "".
  double minimum;        // Numeric options: the allowed interval, infinite
  double maximum;        // where a side is free.
  uint32_t range_flags;  // Bit 0: minimum open; bit 1: maximum open.
} TrajbenchOptionSpecC;

typedef struct TrajbenchPluginEntryC {
  int32_t kind;  // trajbench::PluginKind.
  const char* name;
  const char* version;
  const char* backend_version;
  const char* description;
  uint64_t capabilities;
  int64_t max_variables;
  const TrajbenchOptionSpecC* options;
  uint32_t num_options;
  // Null if the plugin accepts no undeclared keys. Else returns 0 if
  // (key, value) is valid, or nonzero with the reason in `error`.
  int32_t (*validate_extra_option)(const char* key, const char* value,
                                   char* error, size_t error_size);
  // Creates an instance with the given option overrides. On success returns
  // 0 and stores a pointer to the kind's interface (trajbench::Problem*,
  // Transcription*, Solver* or Initializer*) in *object; else nonzero with
  // the reason in `error` (always NUL-terminated).
  int32_t (*create)(const char* const* keys, const char* const* values,
                    size_t count, void** object, char* error,
                    size_t error_size);
  void (*destroy)(void* object);
} TrajbenchPluginEntryC;

typedef struct TrajbenchLibraryDescriptor {
  uint32_t abi_version;   // Always first.
  const char* build_tag;  // Always second.
  const char* error;      // Non-null if the library could not describe itself.
  uint32_t num_entries;
  const TrajbenchPluginEntryC* entries;
} TrajbenchLibraryDescriptor;

typedef const TrajbenchLibraryDescriptor* (*TrajbenchEntryPoint)(void);

}  // extern "C"

namespace trajbench {
namespace internal {

template <class T>
using InterfaceOf = std::conditional_t<
    std::is_base_of_v<Problem, T>, Problem,
    std::conditional_t<
        std::is_base_of_v<Transcription, T>, Transcription,
        std::conditional_t<std::is_base_of_v<Solver, T>, Solver,
                           std::conditional_t<std::is_base_of_v<Initializer, T>,
                                              Initializer, void>>>>;

template <class T>
constexpr PluginKind KindOf() {
  using I = InterfaceOf<T>;
  static_assert(!std::is_void_v<I>,
                "a plugin class derives from Problem, Transcription, Solver "
                "or Initializer");
  if constexpr (std::is_same_v<I, Problem>) return PluginKind::kProblem;
  if constexpr (std::is_same_v<I, Transcription>) {
    return PluginKind::kTranscription;
  }
  if constexpr (std::is_same_v<I, Solver>) return PluginKind::kSolver;
  return PluginKind::kInitializer;
}

inline void WriteError(char* error, size_t size, const std::string& message) {
  if (error == nullptr || size == 0) return;
  size_t n = std::min(size - 1, message.size());
  std::memcpy(error, message.data(), n);
  error[n] = '\0';
}

template <class T>
int32_t CreateInstance(const char* const* keys, const char* const* values,
                       size_t count, void** object, char* error,
                       size_t error_size) noexcept {
  try {
    PluginMeta meta = T::Meta();
    std::vector<std::pair<std::string, std::string>> overrides;
    for (size_t i = 0; i < count; ++i)
      overrides.emplace_back(keys[i], values[i]);
    Options options = Options::Resolve(meta.options, overrides,
                                       meta.validate_extra_option != nullptr);
    for (const auto& [key, value] : options.extras()) {
      std::string why = meta.validate_extra_option(key, value);
      if (!why.empty()) throw OptionError(why);
    }
    InterfaceOf<T>* instance = new T(options);
    *object = instance;
    return 0;
  } catch (const std::exception& e) {
    WriteError(error, error_size, e.what());
  } catch (...) {
    WriteError(error, error_size, "unknown exception");
  }
  return 1;
}

template <class T>
void DestroyInstance(void* object) noexcept {
  delete static_cast<InterfaceOf<T>*>(object);
}

template <class T>
int32_t ValidateExtra(const char* key, const char* value, char* error,
                      size_t error_size) noexcept {
  try {
    std::string why = T::Meta().validate_extra_option(key, value);
    if (why.empty()) return 0;
    WriteError(error, error_size, why);
  } catch (const std::exception& e) {
    WriteError(error, error_size, e.what());
  }
  return 1;
}

// Owns every string and array the C descriptor points into.
struct LibraryStorage {
  std::deque<PluginMeta> metas;
  std::deque<std::string> strings;
  std::deque<std::vector<TrajbenchOptionSpecC>> specs;
  std::vector<TrajbenchPluginEntryC> entries;
  std::string error;
  TrajbenchLibraryDescriptor descriptor{};

  const char* Keep(std::string s) {
    return strings.emplace_back(std::move(s)).c_str();
  }

  template <class T>
  void Add() {
    PluginMeta& meta = metas.emplace_back(T::Meta());
    meta.kind = KindOf<T>();
    auto& spec = specs.emplace_back();
    for (const OptionSpec& o : meta.options) {
      std::string choices;
      for (const std::string& c : o.choices) {
        choices += (choices.empty() ? "" : "|") + c;
      }
      spec.push_back({o.name.c_str(), Keep(std::string(OptionTypeName(o.type))),
                      o.default_value.c_str(), o.description.c_str(),
                      Keep(choices), o.minimum, o.maximum,
                      (o.minimum_open ? 1u : 0u) | (o.maximum_open ? 2u : 0u)});
    }
    TrajbenchPluginEntryC entry{};
    entry.kind = static_cast<int32_t>(meta.kind);
    entry.name = meta.name.c_str();
    entry.version = meta.version.c_str();
    entry.backend_version = meta.backend_version.c_str();
    entry.description = meta.description.c_str();
    entry.capabilities = meta.capabilities;
    entry.max_variables = meta.max_variables;
    entry.options = spec.data();
    entry.num_options = static_cast<uint32_t>(spec.size());
    entry.validate_extra_option =
        meta.validate_extra_option ? &ValidateExtra<T> : nullptr;
    entry.create = &CreateInstance<T>;
    entry.destroy = &DestroyInstance<T>;
    entries.push_back(entry);
  }
};

template <class... Ts>
const TrajbenchLibraryDescriptor* DescribeLibrary() noexcept {
  // A static object, not a leaked pointer: its destructor runs when the
  // host unloads the library, so that loading and unloading a library
  // (discovery, isolated children) leaks nothing.
  static LibraryStorage storage;
  static const TrajbenchLibraryDescriptor* const descriptor = [] {
    LibraryStorage* s = &storage;
    try {
      (s->Add<Ts>(), ...);
    } catch (const std::exception& e) {
      s->entries.clear();
      s->error = std::string("describing the plugins failed: ") + e.what();
    } catch (...) {
      s->entries.clear();
      s->error = "describing the plugins failed";
    }
    s->descriptor.abi_version = TRAJBENCH_ABI_VERSION;
    s->descriptor.build_tag = TRAJBENCH_BUILD_TAG;
    s->descriptor.error = s->error.empty() ? nullptr : s->error.c_str();
    s->descriptor.num_entries = static_cast<uint32_t>(s->entries.size());
    s->descriptor.entries = s->entries.data();
    return &s->descriptor;
  }();
  return descriptor;
}

}  // namespace internal
}  // namespace trajbench

// Defines the library's entry point for the listed plugin classes.
#define TRAJBENCH_PLUGIN(...)                                     \
  extern "C" __attribute__((visibility("default")))               \
  const TrajbenchLibraryDescriptor*                               \
  trajbench_plugin_descriptor(void) {                             \
    return ::trajbench::internal::DescribeLibrary<__VA_ARGS__>(); \
  }                                                               \
  static_assert(true, "")

#endif  // TRAJBENCH_PLUGIN_H_
