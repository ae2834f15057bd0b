// UserError: a mistake in what the user gave (a manifest, a config block, a file), reported as one
// line naming the file, JSON pointer or plugin, and a non-zero exit (2), never a crash.
// A plugin throws it from create() or a constructor when its config or input file is wrong; the
// host catches it wherever the component is built.
#pragma once

#include <stdexcept>

namespace priorlab {

// Default visibility, so that a UserError thrown in a plugin built with hidden visibility is
// caught by type in the host.
class __attribute__((visibility("default"))) UserError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace priorlab
