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
void write_checksums(const std::string& dir, const std::vector<std::string>& paths = {});

// Checks every file DIR/checksums.json lists. Throws UserError naming the first file that is
// missing, of another size or of another content, or the list itself when it is unreadable or of
// another version. `what` names the thing for the message ("checkpoint", "prior"). Without a
// checksums.json: false when `required` is false (a folder from before checksums), else throws.
bool verify_checksums(const std::string& dir, const std::string& what, bool required = false);

}  // namespace priorlab
