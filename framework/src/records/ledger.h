// The results ledger: compact records of finished runs in a folder tracked by git (results/), so
// that a reproduction that spans sittings and machines keeps what it measured while the run
// folders (checkpoints, replay, demonstrations) stay outside the checkout and stay disposable.
//
// A ledger folder is laid out like an output folder of `priorlab run`, so `report` reads either:
//   plans/<manifest>.json          each manifest's runs and labels; run folders relative ("runs/X")
//   runs/<run folder>/             config.json, provenance.json, metrics.csv, updates.csv (its
//                                  metrics to 6 significant digits), eval.json (per-step dynamics
//                                  kept for the first successful test episode only, 6 digits),
//                                  best.json; policy/ with --with-policy
//   stages/<kind>-<key>/record.json  each demos and prior stage a recorded run read: its key,
//                                  config, provenance and the SHA-256 content hash of its output
//   stages/prior-<key>/prior/      the fitted prior's files (checksummed with the record), so that
//                                  a machine of another kernel class continues a reproduction with
//                                  the recorded prior instead of refitting it (docs/portability.md)
// Demonstrations are not stored: they are the demonstrator's driving and regenerate byte for byte
// on any machine, and the runner checks a regenerated one against the hash recorded here (as it
// does a prior fitted again where the ledger's record carries no files).
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/json_util.h"
#include "experiment/plan.h"

namespace priorlab {

struct LedgerAddResult {
  std::vector<std::string> added;    // run folder names recorded now
  std::vector<std::string> already;  // recorded before with the same keys
  std::vector<std::string> skipped;  // "NAME: why" (not finished)
  int stages = 0;                    // demos and prior records written
};

// Records every finished run of the plans in out_dir (plans/*.json, else plan.json) into
// ledger_dir. Throws UserError when a demos or prior stage's content differs from the hash the
// ledger already holds for the same key.
LedgerAddResult ledger_add(const std::string& out_dir, const std::string& ledger_dir, bool with_policy);

// A record folder an add is still writing, or left unfinished (RECORD.partial): never read as a
// record, removed by the next add.
inline bool is_partial_record(const std::filesystem::path& dir) {
  const std::string name = dir.filename().string();
  return name.size() > 8 && name.compare(name.size() - 8, 8, ".partial") == 0;
}

// The content hash of a finished demos or prior stage folder: SHA-256 of demos.h5; for a prior,
// of every file under prior/ (names and bytes, sorted), prior.json without what is not content
// (timings, the demonstration file's path), with its config block's "seed" as priors wrote it
// before the seed became the host's (restored from stage-prior.json when absent).
std::string stage_content_hash(StageKind kind, const std::string& dir);

// SHA-256 of a demonstration file's episodes as format 1 held them: the file's attributes less
// its format version, and each episode's attributes, frames and actions, whatever HDF5's byte
// layout and without the rewards and dones format 2 added (the environment's, recomputed by
// the same steps). Records made from 2026-12-24 keep it as "episodes_sha256", and regenerated
// demonstrations are checked by it, so a format 2 file regenerates a format 1 record's
// demonstrations exactly when their episodes are the same (`priorlab ledger migrate --demos`
// gives an older record its digest from a regenerated format 1 file with its SHA-256).
std::string demos_episodes_sha256(const std::string& demos_h5);

// The ledger's record of a stage: for train and eval, runs/<run folder>/provenance.json's stage
// entry when complete with the same key; for demos and prior, stages/<kind>-<key>/record.json.
// Null when absent.
json ledger_stage_record(const std::string& ledger_dir, const Stage& stage);

// The ledger's folder of a prior stage whose fitted files it carries (stages/prior-KEY/, laid out
// as the stage folder: prior/ and checksums.json over it), checked against its checksums; "" when
// the ledger has no record of it or the record carries no files (recorded before priors were).
std::string ledger_carried_prior(const std::string& ledger_dir, const Stage& stage);

// After a demos or prior stage finished: "" when the ledger has no record of it or the hashes
// agree, else the one-line reason the regenerated output differs.
std::string ledger_check_regenerated(const std::string& ledger_dir, const Stage& stage);

// The ledger's format (ledger.json's "format"): 1, every ledger before it had the file; 2, eval
// keys of unseeded runs hold the seed that draws their test episodes (plan.h, eval_stage_config).
constexpr int kLedgerFormat = 2;
int ledger_format(const std::string& ledger_dir);

// Throws UserError naming `priorlab ledger migrate` when the ledger is of an older format: its
// recorded keys would not match the plan's, and recorded runs would be run again.
void require_current_ledger(const std::string& ledger_dir);

struct LedgerMigration {
  int from = kLedgerFormat, to = kLedgerFormat;
  std::vector<std::string> changed;  // "RUN: eval key OLD -> NEW"
};

// Brings a ledger to kLedgerFormat: 1 -> 2 recomputes the eval key of every recorded run whose
// agent is unseeded (`seeded` answers for a run's config.json), in provenance.json and eval.json,
// and rewrites that record's checksums. A ledger of the current format is left as it is.
LedgerMigration ledger_migrate(const std::string& ledger_dir, const std::function<bool(const json&)>& seeded);

// Gives each demos record whose content_sha256 is that of one of `files` (format 1 files,
// regenerated by the build that recorded it) its episodes_sha256 (demos_episodes_sha256), so that
// demonstrations regenerated in a later format are checked by their episodes. Returns
// "demos-KEY: episodes_sha256 DIGEST (from FILE)" per record changed; a file that matches no
// record is a UserError naming it.
std::vector<std::string> ledger_add_demos_digests(const std::string& ledger_dir,
                                                  const std::vector<std::string>& files);

// A ledger run record's every test episode with its per-step dynamics (speed, accel, ... at six
// significant digits), read back from the record's dynamics.csv.gz, which `ledger add` writes
// beside eval.json (whose dynamics it keeps for one episode). Records added before 2026-12-23
// have none: UserError naming the file.
inline constexpr const char* kDynamicsFile = "dynamics.csv.gz";
void write_ledger_dynamics(const json& eval,
                           const std::string& file);  // nothing when no episode has dynamics
json read_ledger_dynamics(const std::string& run_dir);

}  // namespace priorlab
