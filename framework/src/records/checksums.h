// Checksums of the files priorlab reads back (checkpoints, best policies, demonstrations,
// fitted priors): written beside them as checksums.json once they are complete, verified before
// they are read, so that a truncated, bit-flipped or foreign file is refused with one line
// naming it instead of loading into a crash or a silently wrong run.
#pragma once

#include <string>
#include <vector>

namespace priorlab {

inline constexpr int kChecksumsVersion = 1;
inline constexpr const char* kChecksumsFile = "checksums.json";

// Writes DIR/checksums.json: the size and SHA-256 of every regular file under each of `paths`
// (files or folders, relative to DIR; folders recursively), or under DIR itself when `paths` is
// empty (checksums.json itself excluded). Throws UserError when a file cannot be read or the
// list cannot be written.
void write_checksums(const std::string& dir, const std::vector<std::string>& paths = {},
                     const std::string& list = kChecksumsFile);

// Checks every file DIR/checksums.json (or DIR/LIST) lists. Throws UserError naming the first file that is
// missing, of another size or of another content, or the list itself when it is unreadable or of
// another version. `what` names the thing for the message ("checkpoint", "prior"). Without a
// checksums.json: false when `required` is false (a folder from before checksums), else throws.
bool verify_checksums(const std::string& dir, const std::string& what, bool required = false,
                      const std::string& list = kChecksumsFile);

// A run folder's seals: what each finished stage produced there beside its own checksummed
// folders (train: config.json, metrics.csv, updates.csv; eval: eval.json and its videos), written
// by the stage as it completes and verified by ledger add, report and a rerun.
std::string seal_file(const std::string& stage_kind);  // "checksums-train.json"
std::vector<std::string> seal_paths(const std::string& run_dir, const std::string& stage_kind);
// Verifies one stage's seal in a run folder (false when it has none: a folder from before seals).
bool verify_stage_seal(const std::string& run_dir, const std::string& stage_kind);
// Verifies the seals of the stages a run folder has (none of a folder from before seals: false).
bool verify_run_seals(const std::string& run_dir);

}  // namespace priorlab
