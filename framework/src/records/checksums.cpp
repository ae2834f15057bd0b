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

void write_checksums(const std::string& dir, const std::vector<std::string>& paths, const std::string& list) {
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
  write_json_file((fs::path(dir) / list).string(), {{"format", "priorlab-checksums"},
                                                    {"version", kChecksumsVersion},
                                                    {"algorithm", "sha256"},
                                                    {"files", entries}});
}

bool verify_checksums(const std::string& dir, const std::string& what, bool required,
                      const std::string& list_name) {
  const fs::path list = fs::path(dir) / list_name;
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
      throw UserError(full.string() + ": missing from the " + what + " (" + list_name + " lists it)");
    const auto bytes = fs::file_size(full, ec);
    if (bytes != entry["bytes"].get<std::uintmax_t>())
      throw UserError(full.string() + ": " + std::to_string(bytes) + " bytes, " + list_name + " says " +
                      entry["bytes"].dump() + " (truncated or changed); the " + what + " is corrupt");
    if (sha256_file(full.string()) != entry["sha256"].get<std::string>())
      throw UserError(full.string() + ": content differs from its SHA-256 in " + list_name +
                      " (the file or the list "
                      "is corrupt or was changed); the " +
                      what + " is corrupt");
  }
  return true;
}

}  // namespace priorlab

namespace priorlab {

std::string seal_file(const std::string& stage_kind) { return "checksums-" + stage_kind + ".json"; }

std::vector<std::string> seal_paths(const std::string& run_dir, const std::string& stage_kind) {
  std::vector<std::string> names = stage_kind == "train"
                                       ? std::vector<std::string>{"config.json", "metrics.csv", "updates.csv"}
                                       : std::vector<std::string>{"eval.json", "videos"};
  std::vector<std::string> present;
  std::error_code ec;
  for (const auto& n : names)
    if (fs::exists(fs::path(run_dir) / n, ec)) present.push_back(n);
  return present;
}

bool verify_stage_seal(const std::string& run_dir, const std::string& stage_kind) {
  std::error_code ec;
  if (!fs::exists(fs::path(run_dir) / seal_file(stage_kind), ec)) return false;
  return verify_checksums(run_dir, "run's " + stage_kind + " stage", true, seal_file(stage_kind));
}

bool verify_run_seals(const std::string& run_dir) {
  bool any = false;
  for (const char* kind : {"train", "eval"}) any = verify_stage_seal(run_dir, kind) || any;
  return any;
}

}  // namespace priorlab
