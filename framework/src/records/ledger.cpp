#include "records/ledger.h"

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <unistd.h>
#include <zlib.h>

#include "core/sha256.h"
#include "execution/folder_lock.h"
#include "priorlab/demo_file.h"
#include "priorlab/files.h"
#include "records/checksums.h"
#include "records/records.h"
#include "stages/stage.h"

namespace priorlab {
namespace fs = std::filesystem;

namespace {

// What of prior.json is not the prior: how long the fit took and where the demonstrations were.
void drop_volatile(json& value) {
  if (!value.is_object()) return;
  for (auto it = value.begin(); it != value.end();) {
    const std::string& k = it.key();
    if (k == "demonstrations" || k.find("seconds") != std::string::npos) {
      it = value.erase(it);
    } else {
      drop_volatile(it.value());
      ++it;
    }
  }
}

// The prior's "seed" used to be a key of the plugins' schemas, so a prior saved its
// config block with it; now the host keeps it and the plugin's block has none. The hash is of the
// old form (the seed put back, as the fit read it from the stage's run spec), so that a prior fitted before
// and after that change to the same bits hashes the same and every ledger record made before stays valid.
void restore_config_seed(json& doc, const fs::path& stage_dir) {
  if (!doc.is_object() || !doc.contains("config") || !doc["config"].is_object() ||
      doc["config"].contains("seed"))
    return;
  std::error_code ec;
  const fs::path spec = stage_dir / "stage-prior.json";
  const json prior =
      fs::exists(spec, ec)
          ? read_json_file(spec.string()).value("run", json::object()).value("prior", json::object())
          : json::object();
  doc["config"]["seed"] = prior_block_seed(prior);
}

// A record is written into RECORD.partial (emptied first: a failed add leaves one behind), then
// swapped in whole over RECORD.
fs::path begin_record(const fs::path& to) {
  const fs::path partial = to.string() + ".partial";
  fs::remove_all(partial);
  fs::create_directories(partial);
  return partial;
}
void commit_record(const fs::path& partial, const fs::path& to) {
  fs::remove_all(to);
  fs::rename(partial, to);
}

// gzip's bytes of `data`, made in memory (the file is then written whole, through files::write_file,
// like every other file of a record). The settings are gzopen(…, "wb9")'s, so the bytes are those a
// gzwrite would have written.
std::string gzip(const std::string& data) {
  z_stream z{};
  if (deflateInit2(&z, 9, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    throw std::runtime_error("zlib: deflateInit2 failed");
  std::string out(deflateBound(&z, static_cast<uLong>(data.size())), '\0');
  z.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  z.avail_in = static_cast<uInt>(data.size());
  z.next_out = reinterpret_cast<Bytef*>(out.data());
  z.avail_out = static_cast<uInt>(out.size());
  const int done = deflate(&z, Z_FINISH);
  out.resize(z.total_out);
  deflateEnd(&z);
  if (done != Z_STREAM_END) throw std::runtime_error("zlib: deflate did not finish");
  return out;
}

void copy_if_there(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (fs::exists(from, ec)) fs::copy_file(from, to, fs::copy_options::overwrite_existing);
}

// Six significant digits: the ledger's diagnostics and dynamics feed figures, and the shortest
// round-trip form of a double (up to 17 digits) would double a Table 2's ledger for nothing.
std::string six_digits(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// updates.csv with its metric columns rounded (step, updates: integers, kept).
void copy_updates_compact(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  if (!fs::exists(from, ec)) return;
  std::ifstream in(from);
  std::ostringstream out;
  std::string line;
  if (std::getline(in, line)) out << line << "\n";
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::string field, row;
    for (int column = 0; std::getline(ss, field, ','); ++column) {
      if (column >= 2 && !field.empty()) {
        try {
          field = six_digits(std::stod(field));
        } catch (const std::exception&) {
        }
      }
      row += (column ? "," : "") + field;
    }
    out << row << "\n";
  }
  write_text_file(to.string(), out.str());
}

// eval.json with per-step dynamics kept for the first successful episode only: the vehicle-
// dynamics figure draws one, and fifty would make a Table 2 of 180 runs hundreds of MB.
json compact_eval(json eval) {
  bool kept = false;
  for (auto& e : eval["episodes"]) {
    if (!e.contains("dynamics")) continue;
    if (!kept && e.value("success", false)) {
      kept = true;
      for (auto& [name, series] : e["dynamics"].items())
        for (auto& v : series)
          if (v.is_number_float()) v = std::stod(six_digits(v.get<double>()));
      continue;
    }
    e.erase("dynamics");
  }
  return eval;
}

}  // namespace

// Every test episode's per-step dynamics, which compact_eval drops from eval.json, as one
// gzip-compressed CSV (episode, flow, step, then each series at six significant digits): what a
// claim about the test episodes' speeds (standing times, say) is computed from. zlib writes a
// fixed header (no time stamp), so the same eval.json gives the same bytes.
void write_ledger_dynamics(const json& eval, const std::string& to_file) {
  const fs::path to(to_file);
  std::vector<std::string> names;
  for (const auto& e : eval.value("episodes", json::array()))
    if (e.contains("dynamics")) {
      for (const auto& [name, series] : e["dynamics"].items()) names.push_back(name);
      break;
    }
  if (names.empty()) return;
  std::string csv = "episode,flow,step";
  for (const auto& n : names) csv += "," + n;
  csv += "\n";
  for (const auto& e : eval["episodes"]) {
    if (!e.contains("dynamics")) continue;
    const json& d = e["dynamics"];
    std::size_t steps = 0;
    for (const auto& n : names) steps = std::max(steps, d.value(n, json::array()).size());
    const std::string prefix =
        std::to_string(e.value("index", 0)) + "," + std::to_string(e.value("flow", -1)) + ",";
    for (std::size_t i = 0; i < steps; ++i) {
      csv += prefix + std::to_string(i + 1);
      for (const auto& n : names) {
        const json& series = d.value(n, json::array());
        csv += ",";
        if (i < series.size() && series[i].is_number()) csv += six_digits(series[i].get<double>());
      }
      csv += "\n";
    }
  }
  files::write_file(to.string(), gzip(csv));
}

namespace {

bool stage_complete(const json& provenance, const std::string& kind, const std::string& key) {
  return stage_status_complete(provenance.value("stages", json::object()).value(kind, json::object()), key);
}

// What the results page sets the agents' durations against (Table 3, "in about the expert's
// time"): each kept demonstration's flow, length in steps and outcome, read from demos.h5's
// attributes without its frames. Null when the stage folder has no file (a record copied from
// another ledger).
json demo_episodes_of(const fs::path& stage_dir) {
  const fs::path file = stage_dir / "demos.h5";
  std::error_code ec;
  if (!fs::exists(file, ec)) return nullptr;
  DemoReader reader(file.string());
  json out = json::array();
  for (int i = 0; i < reader.info().episodes; ++i) {
    const DemoEpisode e = reader.episode_header(i);
    out.push_back({{"flow", e.flow}, {"length", e.length}, {"success", e.success}});
  }
  return out;
}

}  // namespace

std::string demos_episodes_sha256(const std::string& demos_h5) {
  DemoReader reader(demos_h5);
  const DemoFileInfo& info = reader.info();
  Sha256 all;
  // Text fields as JSON (lengths and escapes included), numbers and arrays by their bytes.
  all.update(json({{"env", info.env},
                   {"demonstrator", info.demonstrator},
                   {"style", info.style},
                   {"obs_dtype", to_string(info.obs_dtype)},
                   {"obs_shape", info.obs_shape},
                   {"action_names", info.action_names},
                   {"attempts", info.attempts},
                   {"episodes", info.episodes}})
                 .dump());
  all.update(info.action_low.data(), info.action_low.size() * sizeof(float));
  all.update(info.action_high.data(), info.action_high.size() * sizeof(float));
  for (int i = 0; i < info.episodes; ++i) {
    const DemoEpisode e = reader.episode(i);
    all.update(json({{"scenario", e.scenario},
                     {"style", e.style},
                     {"flow", e.flow},
                     {"seed", e.seed},
                     {"length", e.length},
                     {"success", e.success}})
                   .dump());
    all.update(e.obs.data(), e.obs.size());
    all.update(e.actions.data(), e.actions.size() * sizeof(float));
  }
  return all.hex();
}

std::string stage_content_hash(StageKind kind, const std::string& dir) {
  if (kind == StageKind::demos) return sha256_file((fs::path(dir) / "demos.h5").string());
  if (kind != StageKind::prior)
    throw UserError(std::string("no content hash for a ") + to_string(kind) + " stage");
  fs::path root = fs::path(dir) / "prior";
  std::error_code ec;
  if (!fs::is_directory(root, ec)) throw UserError(root.string() + ": no fitted prior");
  std::vector<std::string> files;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it)
    if (it->is_regular_file()) files.push_back(fs::relative(it->path(), root).generic_string());
  std::sort(files.begin(), files.end());
  Sha256 all;
  for (const auto& f : files) {
    std::string digest;
    if (f == "prior.json") {
      json doc = read_json_file((root / f).string());
      drop_volatile(doc);
      restore_config_seed(doc, dir);
      digest = sha256_hex(doc.dump());
    } else {
      digest = sha256_file((root / f).string());
    }
    all.update(f + " " + digest + "\n");
  }
  return all.hex();
}

json ledger_stage_record(const std::string& ledger_dir, const Stage& stage) {
  if (ledger_dir.empty()) return nullptr;
  std::error_code ec;
  if (stage.kind == StageKind::train || stage.kind == StageKind::eval) {
    fs::path prov = fs::path(ledger_dir) / "runs" / fs::path(stage.dir).filename() / "provenance.json";
    if (!fs::exists(prov, ec)) return nullptr;
    verify_checksums(prov.parent_path().string(), "ledger record");
    json p = read_json_file(prov.string());
    if (!stage_complete(p, to_string(stage.kind), stage.key)) return nullptr;
    return p["stages"][to_string(stage.kind)];
  }
  fs::path record = fs::path(ledger_dir) / "stages" / (std::string(to_string(stage.kind)) + "-" + stage.key) /
                    "record.json";
  if (!fs::exists(record, ec)) return nullptr;
  verify_checksums(record.parent_path().string(), "ledger record");
  return read_json_file(record.string());
}

std::string ledger_carried_prior(const std::string& ledger_dir, const Stage& stage) {
  if (ledger_dir.empty() || stage.kind != StageKind::prior) return "";
  const fs::path dir = fs::path(ledger_dir) / "stages" / ("prior-" + stage.key);
  std::error_code ec;
  if (!fs::is_directory(dir / "prior", ec) || !fs::exists(dir / "record.json", ec)) return "";
  verify_checksums(dir.string(), "ledger's carried prior");
  return fs::absolute(dir).lexically_normal().string();
}

std::string ledger_check_regenerated(const std::string& ledger_dir, const Stage& stage) {
  if (stage.kind != StageKind::demos && stage.kind != StageKind::prior) return "";
  json record = ledger_stage_record(ledger_dir, stage);
  if (record.is_null()) return "";
  std::string want = record.value("content_sha256", std::string());
  std::string got = stage_content_hash(stage.kind, stage.dir);
  if (want.empty() || want == got) return "";
  // Demonstrations by their episodes where the record has their digest: format 2 adds rewards.
  if (stage.kind == StageKind::demos && record.contains("episodes_sha256")) {
    want = record["episodes_sha256"].get<std::string>();
    got = demos_episodes_sha256((fs::path(stage.dir) / "demos.h5").string());
    if (want == got) return "";
  }
  return std::string(to_string(stage.kind)) + " " + stage.key + ": regenerated output has SHA-256 " +
         got.substr(0, 16) + "..., the ledger's runs read " + want.substr(0, 16) + "... (" + ledger_dir +
         "/stages/" + to_string(stage.kind) + "-" + stage.key +
         "/record.json): another kind of machine or another build; runs trained on it would not "
         "be comparable with the recorded ones";
}

int ledger_format(const std::string& ledger_dir) {
  std::error_code ec;
  const fs::path file = fs::path(ledger_dir) / "ledger.json";
  if (fs::exists(file, ec)) return read_json_file(file.string()).value("format", 1);
  // A folder with records and no ledger.json was written before formats were numbered.
  return fs::exists(fs::path(ledger_dir) / "runs", ec) ? 1 : kLedgerFormat;
}

void require_current_ledger(const std::string& ledger_dir) {
  std::error_code ec;
  if (ledger_dir.empty() || !fs::exists(ledger_dir, ec)) return;
  const int format = ledger_format(ledger_dir);
  if (format == kLedgerFormat) return;
  if (format > kLedgerFormat)
    throw UserError(ledger_dir + "/ledger.json: ledger format " + std::to_string(format) +
                    " is newer than this priorlab's (" + std::to_string(kLedgerFormat) + ")");
  throw UserError(ledger_dir + ": ledger format " + std::to_string(format) + ", this priorlab's is " +
                  std::to_string(kLedgerFormat) + " (stage keys changed): run `priorlab ledger migrate " +
                  ledger_dir + "` first");
}

namespace {
void write_ledger_format(const fs::path& ledger) {
  write_json_file((ledger / "ledger.json").string(), {{"format", kLedgerFormat},
                                                      {"about",
                                                       "priorlab results ledger (docs/results/README.md); "
                                                       "`priorlab ledger migrate` brings an older one up"}});
}
}  // namespace

std::vector<std::string> ledger_add_demos_digests(const std::string& ledger_dir,
                                                  const std::vector<std::string>& files) {
  std::vector<std::string> changed;
  const fs::path stages = fs::path(ledger_dir) / "stages";
  for (const auto& file : files) {
    const std::string sha = sha256_file(file);
    bool matched = false;
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(stages, ec)) {
      const fs::path rec = entry.path() / "record.json";
      if (entry.path().filename().string().rfind("demos-", 0) != 0 || !fs::exists(rec, ec)) continue;
      verify_checksums(entry.path().string(), "ledger record");
      json kept = read_json_file(rec.string());
      if (kept.value("content_sha256", std::string()) != sha) continue;
      matched = true;
      if (kept.contains("episodes_sha256")) continue;
      kept["episodes_sha256"] = demos_episodes_sha256(file);
      write_json_file(rec.string(), kept);
      fs::remove(entry.path() / kChecksumsFile, ec);
      write_checksums(entry.path().string());
      changed.push_back(entry.path().filename().string() + ": episodes_sha256 " +
                        kept["episodes_sha256"].get<std::string>().substr(0, 16) + "... (from " + file + ")");
    }
    if (!matched)
      throw UserError(file + ": SHA-256 " + sha.substr(0, 16) + "... is no demos record's in " + ledger_dir +
                      "/stages: not the demonstrations a recorded run read");
  }
  return changed;
}

LedgerMigration ledger_migrate(const std::string& ledger_dir,
                               const std::function<bool(const json&)>& seeded) {
  LedgerMigration m;
  fs::path ledger = ledger_dir;
  std::error_code ec;
  if (!fs::is_directory(ledger / "runs", ec))
    throw UserError(ledger_dir + ": not a results ledger (no runs/)");
  m.from = ledger_format(ledger_dir);
  if (m.from > kLedgerFormat) require_current_ledger(ledger_dir);
  if (m.from == kLedgerFormat) return m;
  auto lock = FolderLock::acquire(ledger.string(), "", "priorlab ledger migrate");
  std::vector<fs::path> runs;
  for (const auto& e : fs::directory_iterator(ledger / "runs"))
    if (e.is_directory() && !is_partial_record(e.path())) runs.push_back(e.path());
  std::sort(runs.begin(), runs.end());
  for (const auto& dir : runs) {
    verify_checksums(dir.string(), "ledger record");
    const json config = read_json_file((dir / "config.json").string());
    if (seeded(config)) continue;
    json prov = read_json_file((dir / "provenance.json").string());
    json& stages = prov["stages"];
    if (!stages.contains("eval") || !stages.contains("train")) continue;
    const std::string train_key = stages["train"].value("key", std::string());
    const std::string old_key = stages["eval"].value("key", std::string());
    const std::string new_key = stable_hash(eval_stage_config(config, train_key, false));
    if (old_key == new_key) continue;
    stages["eval"]["key"] = new_key;
    write_json_file((dir / "provenance.json").string(), prov);
    if (fs::exists(dir / "eval.json", ec)) {
      json eval = read_json_file((dir / "eval.json").string());
      eval["key"] = new_key;
      write_json_file((dir / "eval.json").string(), eval, -1);
    }
    fs::remove(dir / kChecksumsFile, ec);
    write_checksums(dir.string());
    m.changed.push_back(dir.filename().string() + ": eval key " + old_key + " -> " + new_key);
  }
  write_ledger_format(ledger);
  m.to = kLedgerFormat;
  return m;
}

namespace {

// A run's input stage (demonstrations or a prior) as a ledger record with its content hash,
// checked against the record of an earlier add; a prior's files travel with it.
void record_input_stage(const fs::path& ledger, const json& stage, std::set<std::string>& seen_stages,
                        LedgerAddResult& result) {
  std::error_code ec;
  StageKind kind;
  if (!parse_stage_kind(stage.value("kind", std::string()), &kind)) return;
  std::string id = std::string(to_string(kind)) + "-" + stage.value("key", std::string());
  if (!seen_stages.insert(id).second) return;
  std::string sdir = stage.value("dir", std::string());
  // A prior read from this ledger's own carried copy is recorded already, with these bits.
  std::error_code same_ec;
  if (fs::equivalent(sdir, ledger / "stages" / id, same_ec)) return;
  // Another ledger's carried prior has its record there instead of a stage's provenance.
  const bool from_record =
      !fs::exists(fs::path(sdir) / "provenance.json", ec) && fs::exists(fs::path(sdir) / "record.json", ec);
  json sprov =
      from_record
          ? read_json_file((fs::path(sdir) / "record.json").string()).value("provenance", json::object())
          : read_json_file((fs::path(sdir) / "provenance.json").string());
  json record = {{"kind", to_string(kind)},
                 {"key", stage.value("key", std::string())},
                 {"content_sha256", stage_content_hash(kind, sdir)},
                 {"provenance", sprov}};
  if (kind == StageKind::demos) {
    if (json episodes = demo_episodes_of(sdir); !episodes.is_null()) record["episodes"] = episodes;
    if (fs::exists(fs::path(sdir) / "demos.h5", ec))
      record["episodes_sha256"] = demos_episodes_sha256((fs::path(sdir) / "demos.h5").string());
  }
  fs::path spec = fs::path(sdir) / (std::string("stage-") + to_string(kind) + ".json");
  if (fs::exists(spec, ec))
    record["config"] = read_json_file(spec.string()).value("run", json::object());
  else if (from_record)
    record["config"] = read_json_file((fs::path(sdir) / "record.json").string()).value("config", json());
  fs::path rec_file = ledger / "stages" / id / "record.json";
  // A prior's files travel with its record (ledger.h); the carried folder is its own source.
  const bool carry =
      kind == StageKind::prior && fs::is_directory(fs::path(sdir) / "prior", ec) &&
      fs::absolute(sdir).lexically_normal() != fs::absolute(rec_file.parent_path()).lexically_normal();
  auto carry_files = [&](const fs::path& record_dir) {
    const fs::path to = record_dir / "prior";
    fs::remove_all(to);
    fs::copy(fs::path(sdir) / "prior", to, fs::copy_options::recursive);
    // The run spec it was fitted from: its content hash reads the prior block's seed there.
    copy_if_there(fs::path(sdir) / "stage-prior.json", record_dir / "stage-prior.json");
  };
  if (fs::exists(rec_file, ec)) {
    verify_checksums(rec_file.parent_path().string(), "ledger record");
    json kept = read_json_file(rec_file.string());
    std::string before = kept.value("content_sha256", std::string());
    // Demonstrations regenerated in another format are the same when their episodes are.
    const bool same_episodes = kept.contains("episodes_sha256") && record.contains("episodes_sha256") &&
                               kept["episodes_sha256"] == record["episodes_sha256"];
    if (before != record["content_sha256"] && !same_episodes)
      throw UserError(rec_file.string() + ": the ledger's " + id + " has SHA-256 " + before.substr(0, 16) +
                      "..., " + sdir + " has " + record["content_sha256"].get<std::string>().substr(0, 16) +
                      "...: its runs were trained on different inputs; record them in another ledger");
    // A record made before priors were carried gets the files now that the same bits are here.
    const bool add_files = carry && !fs::is_directory(rec_file.parent_path() / "prior", ec);
    if (add_files) carry_files(rec_file.parent_path());
    // So does a demonstrations record made before it kept their episodes or their digest (the
    // same file: its SHA-256 matched).
    const bool add_episodes = (record.contains("episodes") && !kept.contains("episodes")) ||
                              (record.contains("episodes_sha256") && !kept.contains("episodes_sha256"));
    if (add_episodes) {
      for (const char* field : {"episodes", "episodes_sha256"})
        if (record.contains(field) && !kept.contains(field)) kept[field] = record[field];
      write_json_file(rec_file.string(), kept);
    }
    if (add_files || add_episodes || !fs::exists(rec_file.parent_path() / kChecksumsFile, ec)) {
      fs::remove(rec_file.parent_path() / kChecksumsFile, ec);
      write_checksums(rec_file.parent_path().string());
    }
    return;
  }
  // Built beside and renamed into place with its checksums: a failure half-way (a full disk)
  // leaves no record that a later add would take for a finished one.
  const fs::path partial = begin_record(rec_file.parent_path());
  write_json_file((partial / "record.json").string(), record);
  if (carry) carry_files(partial);
  // A record edited or damaged later is refused by plan and report, naming the file.
  write_checksums(partial.string());
  commit_record(partial, rec_file.parent_path());
  ++result.stages;
}

// A finished run's compact record: config, provenance, metrics, updates, best.json, the
// evaluation and its dynamics (and the policy with --with-policy). One recorded already with the
// same stages is kept.
void record_run(const fs::path& ledger, const fs::path& dir, const std::string& name, const json& prov,
                bool with_policy, LedgerAddResult& result) {
  std::error_code ec;
  fs::path to = ledger / "runs" / name;
  if (fs::exists(to / "provenance.json", ec) &&
      read_json_file((to / "provenance.json").string()).value("stages", json::object()) ==
          prov.value("stages", json::object())) {
    verify_checksums(to.string(), "ledger record");
    if (!fs::exists(to / kChecksumsFile, ec)) write_checksums(to.string());  // recorded before checksums
    result.already.push_back(name);
    return;
  }
  // What the stages sealed is what gets recorded: a metrics.csv changed since is refused here.
  verify_run_seals(dir.string());
  const fs::path partial = begin_record(to);
  for (const char* f : {"config.json", "provenance.json", "metrics.csv"}) copy_if_there(dir / f, partial / f);
  copy_updates_compact(dir / "updates.csv", partial / "updates.csv");
  copy_if_there(dir / "best" / "best.json", partial / "best.json");
  if (fs::exists(dir / "eval.json", ec)) {
    const json eval = read_json_file((dir / "eval.json").string());
    write_json_file((partial / "eval.json").string(), compact_eval(eval), -1);
    write_ledger_dynamics(eval, (partial / kDynamicsFile).string());
  }
  if (with_policy) {
    fs::path policy =
        fs::exists(dir / "best" / "agent", ec) ? dir / "best" / "agent" : dir / "checkpoint" / "agent";
    if (fs::exists(policy, ec)) fs::copy(policy, partial / "policy", fs::copy_options::recursive);
  }
  write_checksums(partial.string());
  commit_record(partial, to);
  result.added.push_back(name);
}

// The manifest's plan, merged with what the ledger had: a smaller sweep (three seeds of ten)
// never drops the labels of runs recorded before.
void merge_plan(const fs::path& ledger, const fs::path& plan_file, const json& plan,
                const json& recorded_runs) {
  fs::path ledger_plan = ledger / "plans" / plan_file.filename();
  if (plan_file.filename() == "plan.json")
    ledger_plan = ledger / "plans" / (plan.value("name", std::string("experiment")) + ".json");
  std::map<std::string, json> by_dir;
  std::error_code ec;
  if (fs::exists(ledger_plan, ec))
    for (const auto& r : read_json_file(ledger_plan.string()).value("runs", json::array()))
      by_dir[r["dir"]] = r;
  for (const auto& r : recorded_runs) by_dir[r["dir"]] = r;
  json runs = json::array();
  for (auto& [dir, r] : by_dir) runs.push_back(r);
  write_json_file(ledger_plan.string(),
                  {{"name", plan.value("name", std::string())},
                   {"manifest", fs::path(plan.value("manifest", std::string())).filename().string()},
                   {"runs", runs}});
}

}  // namespace

LedgerAddResult ledger_add(const std::string& out_dir, const std::string& ledger_dir, bool with_policy) {
  LedgerAddResult result;
  auto plans = plan_files(out_dir);
  if (plans.empty())
    throw UserError(out_dir + ": no plans/ or plan.json (not an output folder of priorlab run)");
  fs::path ledger = ledger_dir;
  require_current_ledger(ledger_dir);
  fs::create_directories(ledger / "plans");
  {
    std::error_code ec;
    if (!fs::exists(ledger / "ledger.json", ec)) write_ledger_format(ledger);
  }
  // Two `ledger add`s into one ledger at once would interleave their records.
  auto lock = FolderLock::acquire(ledger.string(), "", "priorlab ledger add");
  // What an add that failed half-way (a full disk, a kill) left unfinished goes first.
  for (const char* sub : {"runs", "stages"}) {
    std::error_code ec;
    if (!fs::is_directory(ledger / sub, ec)) continue;
    std::vector<fs::path> partial;
    for (const auto& e : fs::directory_iterator(ledger / sub))
      if (is_partial_record(e.path())) partial.push_back(e.path());
    for (const auto& p : partial) fs::remove_all(p);
  }
  std::set<std::string> seen_runs, seen_stages;
  for (const auto& plan_path : plans) {
    const fs::path plan_file = plan_path;
    json plan = read_json_file(plan_path);
    const json& stages = plan.value("stages", json::array());
    json recorded_runs = json::array();
    for (const auto& run : plan.value("runs", json::array())) {
      fs::path dir = run.value("dir", std::string());
      std::string name = dir.filename().string();
      json entry = run;
      entry["dir"] = "runs/" + name;
      entry.erase("stages");
      std::error_code ec;
      // A run not finished here keeps its label when the ledger recorded it before.
      auto not_finished = [&](const char* why) {
        if (fs::exists(ledger / "runs" / name / "provenance.json", ec))
          recorded_runs.push_back(entry);
        else if (seen_runs.insert(name).second)
          result.skipped.push_back(name + ": " + why);
      };
      fs::path prov_file = dir / "provenance.json";
      if (!fs::exists(prov_file, ec)) {
        not_finished("not started");
        continue;
      }
      json prov = read_json_file(prov_file.string());
      // Finished: every stage of the run complete with the plan's key.
      bool finished = true;
      std::vector<const json*> inputs;
      for (const auto& index : run.value("stages", json::array())) {
        const json& s = stages.at(index.get<std::size_t>());
        std::string kind = s.value("kind", std::string());
        if (kind == "train" || kind == "eval") {
          if (!stage_complete(prov, kind, s.value("key", std::string()))) finished = false;
        } else {
          inputs.push_back(&s);
        }
      }
      if (!finished) {
        not_finished("not finished");
        continue;
      }
      recorded_runs.push_back(entry);
      if (!seen_runs.insert(name).second) continue;
      // Demonstrations and priors: a record with the content hash, checked against an older one.
      for (const json* s : inputs) record_input_stage(ledger, *s, seen_stages, result);
      record_run(ledger, dir, name, prov, with_policy, result);
    }
    merge_plan(ledger, plan_file, plan, recorded_runs);
  }
  return result;
}

json read_ledger_dynamics(const std::string& run_dir) {
  const fs::path file = fs::path(run_dir) / kDynamicsFile;
  gzFile gz = gzopen(file.string().c_str(), "rb");
  if (!gz) throw UserError(file.string() + ": cannot read");
  std::string text;
  char buf[1 << 16];
  int n = 0;
  while ((n = gzread(gz, buf, sizeof buf)) > 0) text.append(buf, static_cast<std::size_t>(n));
  const bool ok = n == 0;
  gzclose(gz);
  if (!ok) throw UserError(file.string() + ": not a gzip file");
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> columns;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) columns.push_back(c);
  }
  if (columns.size() < 3 || columns[0] != "episode")
    throw UserError(file.string() + ": no episode,flow,step header");
  std::map<int, json> episodes;
  while (std::getline(in, line)) {
    std::stringstream ss(line);
    std::vector<std::string> f;
    for (std::string c; std::getline(ss, c, ',');) f.push_back(c);
    if (f.size() < 3) continue;
    json& e = episodes[std::stoi(f[0])];
    if (e.is_null())
      e = {{"index", std::stoi(f[0])}, {"flow", std::stoi(f[1])}, {"dynamics", json::object()}};
    for (std::size_t k = 3; k < columns.size(); ++k)
      e["dynamics"][columns[k]].push_back(k < f.size() && !f[k].empty() ? json(std::stod(f[k]))
                                                                        : json(nullptr));
  }
  json out = json::array();
  for (auto& [i, e] : episodes) out.push_back(std::move(e));
  return out;
}

}  // namespace priorlab
