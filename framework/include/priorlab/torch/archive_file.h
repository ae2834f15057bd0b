// A LibTorch archive saved as a whole file through priorlab/files.h. OutputArchive::save_to(path)
// writes the file itself and, when the disk refuses a write, throws c10::Error from the writer's
// destructor, which ends the process (std::terminate); serialised to memory first, the archive's
// bytes go to disk with one checked write and a rename, and a full disk is one line naming the file.
#pragma once

#include <sstream>
#include <string>

#include <torch/serialize/output-archive.h>

#include "priorlab/files.h"

namespace priorlab::nn {

inline void save_archive_file(torch::serialize::OutputArchive& archive, const std::string& path) {
  std::ostringstream bytes;
  archive.save_to(bytes);
  files::write_file(path, bytes.str());
}

}  // namespace priorlab::nn
