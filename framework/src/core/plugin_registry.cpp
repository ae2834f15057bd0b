#include "core/plugin_registry.h"

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <sstream>

#include <boost/dll/shared_library.hpp>

namespace priorlab {
namespace fs = std::filesystem;

json ResolvedBlock::as_block() const {
  json block = config.is_object() ? config : json::object();
  block["name"] = name;
  return block;
}

PluginRegistry::PluginRegistry() = default;
PluginRegistry::~PluginRegistry() = default;

std::string installation_prefix() {
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return "";
  return exe.parent_path().parent_path().string();
}

std::vector<std::string> PluginRegistry::default_search_paths() {
  std::vector<std::string> paths;
  std::error_code ec;
  // Relative to the executable (bin/priorlab -> lib/priorlab/plugins), in an install as in the
  // build tree; the build's folder only for executables elsewhere (the tests).
  fs::path relative = fs::path(installation_prefix()) / PRIORLAB_INSTALL_PLUGIN_DIR;
  if (fs::is_directory(relative, ec)) {
    paths.push_back(relative.string());
  } else if (fs::is_directory(PRIORLAB_BUILD_PLUGIN_DIR, ec)) {
    paths.push_back(PRIORLAB_BUILD_PLUGIN_DIR);
  }
  if (const char* env = std::getenv("PRIORLAB_PLUGIN_PATH")) {
    std::stringstream parts(env);
    std::string part;
    while (std::getline(parts, part, ':'))
      if (!part.empty()) paths.push_back(part);
  }
  return paths;
}

std::vector<std::string> PluginRegistry::libraries_in(const std::string& directory) {
  std::vector<std::string> files;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(directory, ec))
    if (entry.is_regular_file() && entry.path().extension() == ".so") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());  // a stable order decides who wins a duplicate
  return files;
}

void PluginRegistry::load_directories(const std::vector<std::string>& directories) {
  for (const auto& dir : directories) {
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) {
      errors_.push_back(dir + ": plugin folder does not exist");
      continue;
    }
    for (const auto& file : libraries_in(dir)) load_library(file);
  }
}

bool PluginRegistry::load_library(const std::string& file_in) {
  std::error_code ec;
  std::string file = fs::weakly_canonical(file_in, ec).string();
  if (file.empty()) file = file_in;
  if (libraries_.count(file)) return true;  // the same file reached through two paths

  std::shared_ptr<boost::dll::shared_library> handle;
  try {
    handle = std::make_shared<boost::dll::shared_library>(
        file, boost::dll::load_mode::rtld_now | boost::dll::load_mode::rtld_local);
  } catch (const std::exception& e) {
    errors_.push_back(file + ": cannot be loaded: " + e.what());
    return false;
  }
  if (!handle->has("priorlab_plugin")) {
    errors_.push_back(file + ": no priorlab_plugin entry point (not a priorlab plugin)");
    return false;
  }
  const LibraryDescriptor* descriptor = nullptr;
  try {
    auto& describe = handle->get_alias<const LibraryDescriptor*()>("priorlab_plugin");
    descriptor = describe();
  } catch (const std::exception& e) {
    errors_.push_back(file + ": its descriptor threw: " + e.what());
    return false;
  } catch (...) {
    errors_.push_back(file + ": its descriptor threw a non-standard exception");
    return false;
  }
  if (!descriptor) {
    errors_.push_back(file + ": its descriptor is null");
    return false;
  }
  // Only the first member may be read before the version is known to match.
  if (descriptor->abi_version != kAbiVersion) {
    errors_.push_back(file + ": plugin ABI version " + std::to_string(descriptor->abi_version) +
                      ", this host speaks " + std::to_string(kAbiVersion) + "; rebuild the plugin");
    return false;
  }
  bool all_ok = true;
  for (const auto& c : descriptor->components) {
    if (const LoadedComponent* other = find(c.kind, c.name)) {
      errors_.push_back(file + ": " + to_string(c.kind) + " '" + c.name + "' is already provided by " +
                        other->file + "; skipped");
      all_ok = false;
      continue;
    }
    if (!c.factory) {
      errors_.push_back(file + ": " + to_string(c.kind) + " '" + c.name + "' has no factory; skipped");
      all_ok = false;
      continue;
    }
    auto loaded = std::make_unique<LoadedComponent>();
    try {
      loaded->schema = Schema::parse(c.config_schema.empty() ? "{}" : c.config_schema,
                                     file + ": " + to_string(c.kind) + " '" + c.name + "'");
    } catch (const UserError& e) {
      errors_.push_back(std::string(e.what()) + "; skipped");
      all_ok = false;
      continue;
    }
    loaded->kind = c.kind;
    loaded->name = c.name;
    loaded->description = c.description;
    loaded->library = descriptor->library;
    loaded->library_version = descriptor->version;
    loaded->file = file;
    loaded->factory = c.factory;
    loaded->handle = handle;
    components_.push_back(std::move(loaded));
  }
  libraries_[file] = {{"library", descriptor->library}, {"version", descriptor->version}};
  return all_ok;
}

std::vector<const LoadedComponent*> PluginRegistry::components() const {
  std::vector<const LoadedComponent*> out;
  for (const auto& c : components_) out.push_back(c.get());
  std::sort(out.begin(), out.end(), [](const LoadedComponent* a, const LoadedComponent* b) {
    if (a->kind != b->kind) return a->kind < b->kind;
    return a->name < b->name;
  });
  return out;
}

const LoadedComponent* PluginRegistry::find(ComponentKind kind, const std::string& name) const {
  for (const auto& c : components_)
    if (c->kind == kind && c->name == name) return c.get();
  return nullptr;
}

json PluginRegistry::libraries() const {
  json out = json::object();
  for (const auto& [file, info] : libraries_) out[file] = info;
  return out;
}

namespace {
std::string known_names(const PluginRegistry& registry, ComponentKind kind) {
  std::string names;
  for (const auto* c : registry.components())
    if (c->kind == kind) names += (names.empty() ? "" : ", ") + c->name;
  return names.empty() ? "none loaded" : names;
}
}  // namespace

ResolvedBlock PluginRegistry::resolve(ComponentKind kind, const json& block,
                                      std::vector<SchemaError>* errors) const {
  ResolvedBlock out;
  json config = json::object();
  if (block.is_string()) {
    out.name = block.get<std::string>();
  } else if (block.is_object() && block.contains("name") && block["name"].is_string()) {
    out.name = block["name"].get<std::string>();
    config = block;
    config.erase("name");
  } else {
    errors->push_back(
        {"", std::string("a ") + to_string(kind) + " block is a name or an object with a \"name\""});
    return out;
  }
  const LoadedComponent* component = find(kind, out.name);
  if (!component) {
    errors->push_back({block.is_string() ? "" : "/name", std::string("no ") + to_string(kind) + " named '" +
                                                             out.name +
                                                             "' (loaded: " + known_names(*this, kind) + ")"});
    return out;
  }
  auto problems = component->schema.validate(config);
  for (auto& p : problems)
    errors->push_back({p.pointer, p.message + " [" + to_string(kind) + " '" + out.name + "']"});
  if (!problems.empty()) return out;
  config = component->schema.with_defaults(config);
  // A property added after runs were recorded ("x-priorlab-keyed-when-set": true) is left out of
  // the block while it holds its default, so that the stage keys of those runs (hashes of these
  // blocks) stay valid; the component reads it with its default when absent.
  const json& declared = component->schema.document().value("properties", json::object());
  for (auto it = declared.begin(); it != declared.end(); ++it)
    if (it.value().is_object() && it.value().value("x-priorlab-keyed-when-set", false) &&
        it.value().contains("default") && config.contains(it.key()) &&
        config[it.key()] == it.value()["default"])
      config.erase(it.key());
  // Nested component blocks (an agent's regulariser) are resolved by their own schemas.
  for (const auto& [key, nested_kind] : nested_components(kind, out.name)) {
    if (!config.contains(key) || config[key].is_null()) continue;
    std::vector<SchemaError> nested_errors;
    ResolvedBlock nested = resolve(nested_kind, config[key], &nested_errors);
    for (auto& e : prefixed(nested_errors, "/" + key)) errors->push_back(e);
    if (nested_errors.empty()) config[key] = nested.as_block();
  }
  out.config = config;
  return out;
}

std::vector<std::pair<std::string, ComponentKind>> PluginRegistry::nested_components(
    ComponentKind kind, const std::string& name) const {
  std::vector<std::pair<std::string, ComponentKind>> out;
  const LoadedComponent* component = find(kind, name);
  if (!component) return out;
  const json& props = component->schema.document().value("properties", json::object());
  for (auto it = props.begin(); it != props.end(); ++it) {
    if (!it.value().is_object() || !it.value().contains("x-priorlab-component")) continue;
    ComponentKind nested_kind;
    if (parse_component_kind(it.value()["x-priorlab-component"].get<std::string>(), &nested_kind))
      out.emplace_back(it.key(), nested_kind);
  }
  return out;
}

ComponentNeeds PluginRegistry::needs(ComponentKind kind, const json& block) const {
  ComponentNeeds out;
  std::string name = block.is_string() ? block.get<std::string>() : block.value("name", std::string());
  const LoadedComponent* component = find(kind, name);
  if (!component) return out;
  const json& doc = component->schema.document();
  for (const auto& need : doc.value("x-priorlab-needs", json::array())) {
    if (need == "prior") out.prior = out.demos = true;
    if (need == "demos") out.demos = true;
  }
  json config = block.is_object() ? block : json::object();
  config.erase("name");
  const json seeded = doc.value("x-priorlab-seeded", json(true));
  if (seeded.is_boolean()) {
    out.seeded = seeded.get<bool>();
  } else {
    out.seeded = Schema::from_json(seeded, component->name + " x-priorlab-seeded").validate(config).empty();
  }
  for (const auto& [key, nested_kind] : nested_components(kind, name)) {
    if (!config.contains(key) || config[key].is_null()) continue;
    ComponentNeeds nested = needs(nested_kind, config[key]);
    out.prior = out.prior || nested.prior;
    out.demos = out.demos || nested.demos;
    out.seeded = out.seeded || nested.seeded;
  }
  return out;
}

std::shared_ptr<void> PluginRegistry::create(ComponentKind kind, const json& block, const Context& context) {
  std::vector<SchemaError> problems;
  ResolvedBlock resolved = resolve(kind, block, &problems);
  if (!problems.empty()) {
    std::string text;
    for (const auto& p : problems)
      text += (text.empty() ? "" : "; ") + (p.pointer.empty() ? "" : p.pointer + ": ") + p.message;
    throw UserError(std::string(to_string(kind)) + " " + block.dump() + ": " + text);
  }
  const LoadedComponent* component = find(kind, resolved.name);
  Context ctx = context;
  if (!ctx.factory) ctx.factory = this;
  std::shared_ptr<void> object;
  try {
    object = component->factory(resolved.config, ctx);
  } catch (const std::exception& e) {
    throw UserError(component->file + ": " + to_string(kind) + " '" + resolved.name +
                    "' failed to start: " + e.what());
  } catch (...) {
    throw UserError(component->file + ": " + to_string(kind) + " '" + resolved.name +
                    "' failed to start with a non-standard exception");
  }
  if (!object)
    throw UserError(component->file + ": " + to_string(kind) + " '" + resolved.name +
                    "' factory returned nothing");
  // The object's code lives in the library: destroy the object first, then let the library go.
  auto handle = component->handle;
  void* raw = object.get();
  return std::shared_ptr<void>(raw, [object, handle](void*) mutable {
    object.reset();
    handle.reset();
  });
}

}  // namespace priorlab
