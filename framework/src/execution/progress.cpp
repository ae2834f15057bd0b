#include "execution/progress.h"

#include <cstdio>
#include <filesystem>

#include <unistd.h>

#include "core/json_util.h"
#include "execution/process.h"
#include "stages/stage.h"

namespace priorlab {

std::string format_duration(double seconds) {
  if (seconds < 0) return "?";
  long s = static_cast<long>(seconds + 0.5);
  char out[32];
  if (s >= 3600)
    std::snprintf(out, sizeof out, "%ldh%02ldm", s / 3600, (s / 60) % 60);
  else if (s >= 60)
    std::snprintf(out, sizeof out, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(out, sizeof out, "%lds", s);
  return out;
}

ProgressDisplay::ProgressDisplay(bool quiet) : tty_(::isatty(2) != 0), quiet_(quiet) {
  last_plain_ = monotonic_seconds();
}

std::string ProgressDisplay::describe(const ProgressLine& line) const {
  std::string text = one_line(line.label, 100000);
  std::error_code ec;
  if (!std::filesystem::exists(line.progress_file, ec)) return text + ": running";
  try {
    json p = read_json_file(line.progress_file);
    char buf[256];
    std::string unit = p.value("kind", "") == "train"   ? " steps"
                       : p.value("kind", "") == "demos" ? " demos"
                                                        : " episodes";
    std::snprintf(buf, sizeof buf, ": %ld/%ld%s, %.1f/s, ETA %s", p.value("done", 0L), p.value("total", 0L),
                  unit.c_str(), p.value("per_s", 0.0), format_duration(p.value("eta_s", -1.0)).c_str());
    text += buf;
    if (p.contains("rolling_success")) {
      std::snprintf(buf, sizeof buf, ", success %.2f", p["rolling_success"].get<double>());
      text += buf;
    }
    if (p.contains("episode")) text += ", episode " + std::to_string(p["episode"].get<long>());
  } catch (...) {
    text += ": running";
  }
  return text;
}

void ProgressDisplay::message(const std::string& text) {
  if (quiet_) return;
  if (tty_ && drawn_ > 0) {
    std::fprintf(stderr, "\x1b[%dA\x1b[J", drawn_);
    drawn_ = 0;
  }
  // Labels are a manifest's strings: one line each, whatever they hold (no cursor movement).
  std::fprintf(stderr, "%s\n", one_line(text, 100000).c_str());
  std::fflush(stderr);
}

void ProgressDisplay::update(const std::vector<ProgressLine>& running) {
  if (quiet_) return;
  if (tty_) {
    if (drawn_ > 0) std::fprintf(stderr, "\x1b[%dA\x1b[J", drawn_);
    for (const auto& line : running) std::fprintf(stderr, "  %s\n", describe(line).c_str());
    drawn_ = static_cast<int>(running.size());
    std::fflush(stderr);
    return;
  }
  double now = monotonic_seconds();
  if (now - last_plain_ < 30.0) return;
  last_plain_ = now;
  for (const auto& line : running) std::fprintf(stderr, "progress %s\n", describe(line).c_str());
  std::fflush(stderr);
}

void ProgressDisplay::finish() {
  if (tty_ && drawn_ > 0) std::fprintf(stderr, "\x1b[%dA\x1b[J", drawn_);
  drawn_ = 0;
}

}  // namespace priorlab
