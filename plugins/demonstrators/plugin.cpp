// The demonstrators plugin library: experts that produce demonstrations (see README.md).
#include "catalog.h"
#include "priorlab/abi.h"

namespace {

const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor descriptor = [] {
    priorlab::LibraryDescriptor d{priorlab::kAbiVersion, "demonstrators", "0.1.0", {}};
    for (const auto& entry : priorlab::demonstrators::catalog()) {
      std::string name = entry.name;
      d.components.push_back({priorlab::ComponentKind::demonstrator, entry.name, entry.description,
                              entry.schema,
                              [name](const nlohmann::json& config, const priorlab::Context& context) {
                                std::shared_ptr<priorlab::Demonstrator> object =
                                    priorlab::demonstrators::make_demonstrator(name, config, context);
                                return std::static_pointer_cast<void>(object);
                              }});
    }
    return d;
  }();
  return &descriptor;
}

}  // namespace

PRIORLAB_PLUGIN(describe)
