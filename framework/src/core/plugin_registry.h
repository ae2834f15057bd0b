// Finds plugin libraries, checks their ABI, and builds components from config blocks.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/schema.h"
#include "priorlab/abi.h"

namespace boost::dll {
class shared_library;
}

namespace priorlab {

struct LoadedComponent {
  // First member, so destroyed last: the factory's code lives in the library.
  std::shared_ptr<boost::dll::shared_library> handle;
  ComponentKind kind;
  std::string name;
  std::string description;
  std::string library;  // descriptor's library name
  std::string library_version;
  std::string file;  // absolute path of the shared library
  Schema schema;
  Factory factory;
};

// What a component block asks of the stages before it, from its schema's annotations (and those
// of the component blocks nested in it):
//   "x-priorlab-needs": ["prior"] or ["demos"]: the inputs it cannot run without (a prior implies
//     the demonstrations it is fitted on);
//   "x-priorlab-seeded": false, or a JSON schema its config matches exactly when it draws random
//     numbers: runs that differ only in their seed are then one run (BC acting on the prior's mean).
// Absent annotations mean no needs and seeded.
struct ComponentNeeds {
  bool prior = false;
  bool demos = false;
  bool seeded = false;
};

// A component block after resolution: its name and its config with every default filled in.
struct ResolvedBlock {
  std::string name;
  json config;
  json as_block() const;  // {"name": name, ...config}
};

// The folder above the running executable's bin/: an install's prefix or the build folder.
std::string installation_prefix();

class PluginRegistry : public ComponentFactory {
 public:
  PluginRegistry();
  ~PluginRegistry() override;

  // The build's plugin folder (when it exists) and PRIORLAB_PLUGIN_PATH, in that order.
  static std::vector<std::string> default_search_paths();

  // The libraries load_directories loads from one folder: its *.so files (not recursively), sorted.
  static std::vector<std::string> libraries_in(const std::string& directory);
  // Loads every *.so in each folder (not recursively). Problems are collected in errors(); the
  // registry keeps what loaded.
  void load_directories(const std::vector<std::string>& directories);
  // Loads one library; returns false (and records a one-line error naming the file) on failure.
  bool load_library(const std::string& file);

  const std::vector<std::string>& errors() const { return errors_; }
  std::vector<const LoadedComponent*> components() const;
  const LoadedComponent* find(ComponentKind kind, const std::string& name) const;
  // Loaded libraries: file -> {library name, version}.
  json libraries() const;

  // Checks a block against its component's schema (nested component blocks too, declared by
  // "x-priorlab-component": "<kind>" in the schema) and returns it with defaults filled in.
  // Errors carry pointers relative to the block.
  ResolvedBlock resolve(ComponentKind kind, const json& block, std::vector<SchemaError>* errors) const;

  // The component's nested component blocks, as its schema declares them ("x-priorlab-component":
  // "<kind>" on a property): property name -> kind, in the schema's order. Empty when unknown.
  std::vector<std::pair<std::string, ComponentKind>> nested_components(ComponentKind kind,
                                                                       const std::string& name) const;

  // The needs of a resolved block (see ComponentNeeds); an unknown component needs nothing.
  ComponentNeeds needs(ComponentKind kind, const json& resolved_block) const;

  std::shared_ptr<void> create(ComponentKind kind, const json& block, const Context& context) override;

  template <class Interface>
  std::shared_ptr<Interface> create_as(ComponentKind kind, const json& block, const Context& context) {
    return std::static_pointer_cast<Interface>(create(kind, block, context));
  }

 private:
  std::vector<std::unique_ptr<LoadedComponent>> components_;
  std::map<std::string, json> libraries_;  // canonical file -> info
  std::vector<std::string> errors_;
};

}  // namespace priorlab
