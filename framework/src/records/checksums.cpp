#include "records/checksums.h"

#include <algorithm>
#include <filesystem>

#include "core/json_util.h"
#include "core/sha256.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

void list_files(const fs::path& dir, const fs::path& under, std::vector<std::string>& files) {
  std::error_code ec;
  const fs::path full = dir / under;
  if (fs::is_regular_file(full, ec)) {
    files.push_back(under.generic_string());
    return;
  }
  if (!fs::is_directory(full, ec)) throw UserError(full.string() + ": missing, cannot take its checksum");
  for (auto it = fs::recursive_directory_iterator(full); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_regular_file()) continue;
    std::string rel = fs::relative(it->path(), dir).generic_string();
    if (rel != kChecksumsFile) files.push_back(rel);
  }
}

}  // namespace

void write_checksums(const std::string& dir, const std::vector<std::string>& paths) {
  std::vector<std::string> files;
  if (paths.empty()) list_files(dir, ".", files);
  for (const auto& p : paths) list_files(dir, p, files);
  for (auto& f : files)
    if (f.rfind("./", 0) == 0) f = f.substr(2);
  std::sort(files.begin(), files.end());
  json entries = json::object();
  for (const auto& f : files) {
    const fs::path full = fs::path(dir) / f;
    entries[f] = {{"bytes", fs::file_size(full)}, {"sha256", sha256_file(full.string())}};
  }
  write_json_file((fs::path(dir) / kChecksumsFile).string(), {{"format", "priorlab-checksums"},
                                                              {"version", kChecksumsVersion},
                                                              {"algorithm", "sha256"},
                                                              {"files", entries}});
}

bool verify_checksums(const std::string& dir, const std::string& what, bool required) {
  const fs::path list = fs::path(dir) / kChecksumsFile;
  std::error_code ec;
  if (!fs::exists(list, ec)) {
    if (required) throw UserError(list.string() + ": missing, so the " + what + " cannot be trusted");
    return false;
  }
  json doc;
  try {
    doc = read_json_file(list.string());
  } catch (const UserError& e) {
    throw UserError(std::string(e.what()) + " (the " + what + "'s checksums are damaged)");
  }
  if (!doc.is_object() || doc.value("format", std::string()) != "priorlab-checksums" ||
      !doc.contains("files") || !doc["files"].is_object())
    throw UserError(list.string() + ": not a priorlab checksum list (the " + what +
                    "'s checksums are damaged)");
  if (!doc["version"].is_number_integer() || doc["version"].get<int>() != kChecksumsVersion)
    throw UserError(list.string() + ": checksum list version " + doc["version"].dump() +
                    ", this priorlab reads " + std::to_string(kChecksumsVersion));
  for (const auto& [name, entry] : doc["files"].items()) {
    const fs::path full = fs::path(dir) / name;
    if (!entry.is_object() || !entry.contains("bytes") || !entry["bytes"].is_number_unsigned() ||
        !entry.contains("sha256") || !entry["sha256"].is_string())
      throw UserError(list.string() + ": damaged entry for " + name);
    if (!fs::is_regular_file(full, ec))
      throw UserError(full.string() + ": missing from the " + what + " (checksums.json lists it)");
    const auto bytes = fs::file_size(full, ec);
    if (bytes != entry["bytes"].get<std::uintmax_t>())
      throw UserError(full.string() + ": " + std::to_string(bytes) + " bytes, checksums.json says " +
                      entry["bytes"].dump() + " (truncated or changed); the " + what + " is corrupt");
    if (sha256_file(full.string()) != entry["sha256"].get<std::string>())
      throw UserError(full.string() +
                      ": content differs from its SHA-256 in checksums.json (the file or the list "
                      "is corrupt or was changed); the " +
                      what + " is corrupt");
  }
  return true;
}

}  // namespace priorlab
