// The plugin ABI: what a priorlab plugin library exports and what the host reads from it.
//
// A library exports exactly one entry point, the Boost.DLL alias `priorlab_plugin`, of type
// `const priorlab::LibraryDescriptor* ()`. The descriptor's first member is the ABI version as a
// plain integer so that the host can compare it before it touches anything whose layout the
// version governs. Bump kAbiVersion whenever a struct or interface in these headers changes.
//
// Plugins are built with hidden visibility: the entry point is the only exported symbol.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace priorlab {

// 2: Agent::save_policy/load_policy; 3: Scene::facts; 4: Scene::lists (the ego's path);
// 5: Agent::profile/reset_profile (updates.csv's time split)
inline constexpr std::uint32_t kAbiVersion = 5;

enum class ComponentKind { environment, demonstrator, prior, regulariser, agent };

const char* to_string(ComponentKind kind);
bool parse_component_kind(const std::string& text, ComponentKind* kind);

// How a plugin tells the host (and through it the run's log) about something. The host's test
// fixture turns any warning or error into a test failure.
enum class LogLevel { debug, info, warning, error };
class Log {
 public:
  virtual ~Log() = default;
  virtual void write(LogLevel level, const std::string& source, const std::string& message) = 0;
};

class Environment;
class Prior;
struct EnvSpec;

// Lets a component assemble itself from other components, possibly living in other libraries
// (an agent builds its regulariser this way). The returned object keeps its library loaded.
class ComponentFactory {
 public:
  virtual ~ComponentFactory() = default;
  // `block` is a component block: {"name": ..., <config>} or a bare name string. The config is
  // validated against the component's schema and completed with its defaults first.
  virtual std::shared_ptr<void> create(ComponentKind kind, const nlohmann::json& block,
                                       const struct Context& context) = 0;
};

// Everything a factory may need besides its own config. Pointers are owned by the host and
// outlive the component.
struct Context {
  std::uint64_t seed = 0;
  int threads = 1;             // CPU threads this process may use (torch intra-op, BLAS)
  std::string device = "cpu";  // "cpu" or "cuda"
  std::string work_dir;        // stage folder: where the component may keep files
  Log* log = nullptr;
  ComponentFactory* factory = nullptr;
  const EnvSpec* env_spec = nullptr;  // for agents: the environment they act in
  std::shared_ptr<Prior> prior;       // for agents: the fitted expert prior, if any
  std::string demonstrations;         // for agents that learn from data (gail, bc): HDF5 path

  void info(const std::string& source, const std::string& message) const {
    if (log) log->write(LogLevel::info, source, message);
  }
  void warn(const std::string& source, const std::string& message) const {
    if (log) log->write(LogLevel::warning, source, message);
  }
};

// A factory gets its config already validated and completed with the schema's defaults.
using Factory = std::function<std::shared_ptr<void>(const nlohmann::json& config, const Context& context)>;

struct ComponentDescriptor {
  ComponentKind kind;
  std::string name;           // unique per kind across all loaded libraries
  std::string description;    // one line
  std::string config_schema;  // JSON Schema (draft 7) of the config block, with defaults
  Factory factory;
};

struct LibraryDescriptor {
  std::uint32_t abi_version;  // must stay the first member (see above)
  std::string library;        // e.g. "env_classic"
  std::string version;        // the library's own version, recorded in provenance
  std::vector<ComponentDescriptor> components;
};

// Helper for factories: wraps a concrete object as the type-erased pointer the host expects.
// The host casts it back to the interface of the component's kind, so T must derive from the
// interface of that kind (Environment, Agent, ...) and the pointer stored is to that base.
template <class Interface, class Concrete, class... Args>
std::shared_ptr<void> make_component(Args&&... args) {
  std::shared_ptr<Interface> object = std::make_shared<Concrete>(std::forward<Args>(args)...);
  return std::static_pointer_cast<void>(object);
}

inline const char* to_string(ComponentKind kind) {
  switch (kind) {
    case ComponentKind::environment:
      return "environment";
    case ComponentKind::demonstrator:
      return "demonstrator";
    case ComponentKind::prior:
      return "prior";
    case ComponentKind::regulariser:
      return "regulariser";
    case ComponentKind::agent:
      return "agent";
  }
  return "unknown";
}

inline bool parse_component_kind(const std::string& text, ComponentKind* kind) {
  for (ComponentKind k : {ComponentKind::environment, ComponentKind::demonstrator, ComponentKind::prior,
                          ComponentKind::regulariser, ComponentKind::agent}) {
    if (text == to_string(k)) {
      *kind = k;
      return true;
    }
  }
  return false;
}

}  // namespace priorlab

// Exports the library's descriptor function as the `priorlab_plugin` entry point.
// Usage, once per library:  PRIORLAB_PLUGIN(describe)  with
//   const priorlab::LibraryDescriptor* describe();
#include <boost/dll/alias.hpp>
#define PRIORLAB_PLUGIN(function) BOOST_DLL_ALIAS(function, priorlab_plugin)
