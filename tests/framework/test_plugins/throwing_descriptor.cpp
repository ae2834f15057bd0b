// A plugin whose descriptor function throws.
#include <stdexcept>

#include "priorlab/abi.h"

namespace {
const priorlab::LibraryDescriptor* describe() { throw std::runtime_error("descriptor exploded"); }
}  // namespace
PRIORLAB_PLUGIN(describe)
