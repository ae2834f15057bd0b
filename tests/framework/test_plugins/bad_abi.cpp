// A plugin built against another ABI version: the host must refuse it by name.
#include "priorlab/abi.h"

namespace {
const priorlab::LibraryDescriptor* describe() {
  static const priorlab::LibraryDescriptor d{priorlab::kAbiVersion + 998, "bad_abi", "0.0.1", {}};
  return &d;
}
}  // namespace
PRIORLAB_PLUGIN(describe)
