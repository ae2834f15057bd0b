#include "records/records.h"
#include "core/kernels.h"
#include "execution/process.h"
#include "priorlab/files.h"

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <H5public.h>
#include <fcntl.h>
#include <unistd.h>
#include <nlohmann/json.hpp>

namespace priorlab {
namespace fs = std::filesystem;

std::string run_command(const std::vector<std::string>& argv, int* exit_status) {
  ProcessResult r = run_process(argv);
  if (exit_status) *exit_status = r.exit_code;
  std::string out = std::move(r.out);
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r' || out.back() == ' ')) out.pop_back();
  return out;
}

std::string now_iso8601() {
  auto now = std::chrono::system_clock::now();
  std::time_t t = std::chrono::system_clock::to_time_t(now);
  std::tm tm{};
  ::gmtime_r(&t, &tm);
  char text[32];
  std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return text;
}

json provenance_base() {
  static json cached = [] {
    json p;
    std::string src = PRIORLAB_SOURCE_DIR;
    std::string commit = run_command({"git", "-C", src, "rev-parse", "HEAD"});
    std::string dirty = run_command({"git", "-C", src, "status", "--porcelain", "--untracked-files=no"});
    p["git"] = {
        {"commit", commit.empty() ? "unknown" : commit}, {"dirty", !dirty.empty()}, {"source_dir", src}};
    char host[256] = {0};
    ::gethostname(host, sizeof host - 1);
    p["host"] = host;
    // The machine, for the CPU-hours and timings a report states.
    std::string cpu = cpuinfo_field("model name");
    // The model name does not decide the bits (AVX-512 and AVX2-only machines both read "AMD
    // EPYC"): the flags the kernel dispatchers test do; each stage records the kernels they chose.
    p["machine"] = {{"cpu", cpu.empty() ? "unknown" : cpu},
                    {"cores", static_cast<int>(std::thread::hardware_concurrency())},
                    {"cpu_flags", dispatch_cpu_flags()}};
    unsigned maj = 0, min = 0, rel = 0;
    H5get_libversion(&maj, &min, &rel);
    p["versions"] = {{"priorlab", PRIORLAB_VERSION},
                     {"compiler", __VERSION__},
                     {"nlohmann_json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                           std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                                           std::to_string(NLOHMANN_JSON_VERSION_PATCH)},
                     {"hdf5", std::to_string(maj) + "." + std::to_string(min) + "." + std::to_string(rel)}};
    return p;
  }();
  return cached;
}

json read_stage_status(const std::string& dir, const std::string& kind) {
  fs::path file = fs::path(dir) / "provenance.json";
  std::error_code ec;
  if (!fs::exists(file, ec)) return json::object();
  try {
    json p = read_json_file(file.string());
    if (p.contains("stages") && p["stages"].contains(kind)) return p["stages"][kind];
  } catch (const UserError&) {
  }
  return json::object();
}

void update_stage_status(const std::string& dir, const std::string& kind, const json& fields,
                         const json& base) {
  fs::path file = fs::path(dir) / "provenance.json";
  json p = base.is_object() ? base : json::object();
  std::error_code ec;
  if (fs::exists(file, ec)) {
    try {
      p = read_json_file(file.string());
      // Fresh process-level facts (commit, versions) replace the old ones.
      for (auto it = base.begin(); it != base.end(); ++it)
        if (it.key() != "stages") p[it.key()] = it.value();
    } catch (const UserError&) {
    }
  }
  json& stage = p["stages"][kind];
  for (auto it = fields.begin(); it != fields.end(); ++it) stage[it.key()] = it.value();
  // The folder's status is the worst of its stages: failed > interrupted > running > complete.
  std::string overall = "complete";
  auto rank = [](const std::string& s) {
    if (s == "failed") return 4;
    if (s == "interrupted") return 3;
    if (s == "running") return 2;
    if (s == "complete") return 1;
    return 0;
  };
  int worst = 0;
  for (auto it = p["stages"].begin(); it != p["stages"].end(); ++it) {
    std::string s = it.value().value("status", std::string());
    if (rank(s) > worst) {
      worst = rank(s);
      overall = s;
    }
  }
  p["status"] = overall;
  // Start and end of the folder's work: first start, last end.
  std::string started, ended;
  for (auto it = p["stages"].begin(); it != p["stages"].end(); ++it) {
    std::string s = it.value().value("started", std::string());
    std::string e = it.value().value("ended", std::string());
    if (!s.empty() && (started.empty() || s < started)) started = s;
    if (!e.empty() && e > ended) ended = e;
  }
  if (!started.empty()) p["started"] = started;
  if (!ended.empty()) p["ended"] = ended;
  fs::create_directories(dir, ec);
  write_json_file(file.string(), p);
}

bool has_checkpoint(const std::string& run_dir) {
  std::error_code ec;
  return fs::exists(fs::path(run_dir) / "checkpoint" / "state.json", ec);
}

const char* MetricsWriter::header() {
  return "step,episode,return,success,length,rolling_success_rate,outcome\n";
}

namespace {
// A resumable CSV: its header and rows as they are on disk (none when the file is missing).
struct CsvLines {
  std::string header;
  std::vector<std::string> rows;
};
CsvLines read_csv_lines(const std::string& path) {
  CsvLines out;
  std::ifstream in(path);
  std::string line;
  if (std::getline(in, line)) out.header = line;
  while (std::getline(in, line)) out.rows.push_back(line);
  return out;
}
std::size_t fields_of(const std::string& row) {
  return static_cast<std::size_t>(std::count(row.begin(), row.end(), ',')) + 1;
}
// Appends a row with one write(2): the kernel has it once this returns, so a SIGKILL of this process
// loses nothing. A write the kernel refused (a full disk, a file-size limit, an unwritable folder)
// stops the stage naming the file; a half-written row is dropped on resume.
void append_row(int fd, const std::string& path, const std::string& text) {
  files::write_all(fd, path, text.data(), text.size());
}
// Rewrites path as content (the rows a resumed run keeps) and opens it for appending.
int rewrite_for_append(const std::string& path, const std::string& content) {
  write_text_file(path, content);
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) files::fail(path, "cannot append", errno);
  return fd;
}
}  // namespace

MetricsWriter::MetricsWriter(const std::string& path, long keep_episodes) : path_(path) {
  std::string content = header();
  long kept = 0;
  for (const auto& row : read_csv_lines(path).rows) {
    // A row cut short by a kill has no newline and fewer fields: drop it.
    if (kept >= keep_episodes || fields_of(row) != 7) break;
    content += row + "\n";
    ++kept;
  }
  file_ = rewrite_for_append(path, content);
}

MetricsWriter::~MetricsWriter() {
  if (file_ >= 0) ::close(file_);
}

void MetricsWriter::append(long step, long episode, double episode_return, bool success, long length,
                           double rolling_success_rate, const std::string& outcome) {
  std::string row = std::to_string(step) + "," + std::to_string(episode) + "," +
                    format_number(episode_return) + "," + (success ? "1" : "0") + "," +
                    std::to_string(length) + "," + format_number(rolling_success_rate) + "," + outcome + "\n";
  append_row(file_, path_, row);  // flushed: the kernel has it, a SIGKILL of this process loses nothing
}

namespace {
double seconds_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

bool UpdatesWriter::is_timing_column(const std::string& name) {
  return std::find(kTimingColumns.begin(), kTimingColumns.end(), name) != kTimingColumns.end();
}

UpdatesWriter::UpdatesWriter(const std::string& path, long keep_until_step, long every)
    : path_(path), every_(std::max(1L, every)) {
  CsvLines csv = read_csv_lines(path);
  std::string content;
  if (!csv.header.empty()) {
    // The header fixes the columns of a resumed run: its leading step, updates and timing
    // columns, then the metrics.
    std::stringstream names(csv.header);
    std::string name;
    for (int index = 0; std::getline(names, name, ','); ++index) {
      const bool leading = columns_.empty() && (index < 2 || is_timing_column(name));
      (leading ? fixed_ : columns_).push_back(name);
    }
    content = csv.header + "\n";
  }
  for (const auto& row : csv.rows) {
    // Rows past the checkpoint are written again; a row cut short by a kill is dropped.
    if (fields_of(row) != fixed_.size() + columns_.size() ||
        std::stol(row.substr(0, row.find(','))) > keep_until_step)
      break;
    content += row + "\n";
  }
  file_ = rewrite_for_append(path, content);
  last_step_ = keep_until_step;
  last_time_ = seconds_now();
}

UpdatesWriter::~UpdatesWriter() {
  if (file_ >= 0) ::close(file_);
}

void UpdatesWriter::add(long step, const std::map<std::string, double>& metrics) {
  if (metrics.empty()) return;
  for (const auto& [name, value] : metrics) {
    // The fixed columns are the writer's own ("updates": the updates this run averaged).
    if (!std::isfinite(value) || name == "step" || name == "updates") continue;
    sums_[name] += value;
    ++counts_[name];
  }
  ++updates_;
  if (++count_ >= every_) write_row(step);
}

void UpdatesWriter::write_row(long step) {
  if (fixed_.empty()) {
    fixed_ = {"step", "updates"};
    fixed_.insert(fixed_.end(), kTimingColumns.begin(), kTimingColumns.end());
    for (const auto& [name, sum] : sums_) columns_.push_back(name);
    std::string header;
    for (const auto& name : fixed_) header += (header.empty() ? "" : ",") + name;
    for (const auto& name : columns_) header += "," + name;
    append_row(file_, path_, header + "\n");
  }
  const double now = seconds_now(), dt = now - last_time_;
  std::map<std::string, double> split = split_ ? split_() : std::map<std::string, double>();
  split["wall_s"] = dt;
  split["steps_per_s"] = dt > 0 ? static_cast<double>(step - last_step_) / dt : 0.0;
  if (split.count("observe_s") && split.count("act_s") && split.count("env_s"))
    split["other_s"] = dt - split["observe_s"] - split["act_s"] - split["env_s"];
  std::string row = std::to_string(step) + "," + std::to_string(updates_);
  for (std::size_t i = 2; i < fixed_.size(); ++i) {
    auto part = split.find(fixed_[i]);
    row += ",";
    if (part != split.end()) row += format_number(part->second);
  }
  for (const auto& name : columns_) {
    auto n = counts_.find(name);
    row += ",";
    if (n != counts_.end() && n->second > 0)
      row += format_number(sums_[name] / static_cast<double>(n->second));
  }
  append_row(file_, path_, row + "\n");
  sums_.clear();
  counts_.clear();
  count_ = 0;
  last_step_ = step;
  last_time_ = now;
}

json UpdatesWriter::window_json() const {
  return {{"updates", updates_}, {"count", count_}, {"sums", sums_}, {"counts", counts_}};
}

void UpdatesWriter::restore_window(const json& window) {
  if (window.is_null()) return;
  updates_ = window.at("updates").get<long>();
  count_ = window.at("count").get<long>();
  sums_ = window.at("sums").get<std::map<std::string, double>>();
  counts_ = window.at("counts").get<std::map<std::string, long>>();
}

std::vector<MetricsRow> read_metrics(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw UserError(path + ": cannot open");
  std::vector<MetricsRow> rows;
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 || line.empty()) continue;
    std::stringstream fields(line);
    std::vector<std::string> f;
    std::string part;
    while (std::getline(fields, part, ',')) f.push_back(part);
    if (f.size() < 6) throw UserError(path + ":" + std::to_string(number) + ": expected 7 fields");
    try {
      MetricsRow r;
      r.step = std::stol(f[0]);
      r.episode = std::stol(f[1]);
      r.episode_return = std::stod(f[2]);
      r.success = f[3] == "1";
      r.length = std::stol(f[4]);
      r.rolling_success_rate = std::stod(f[5]);
      r.outcome = f.size() > 6 ? f[6] : "";
      rows.push_back(r);
    } catch (const std::exception&) {
      throw UserError(path + ":" + std::to_string(number) + ": not a metrics row");
    }
  }
  return rows;
}

}  // namespace priorlab
