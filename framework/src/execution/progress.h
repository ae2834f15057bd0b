// What a person sees while a plan runs: live lines on a terminal, plain lines otherwise.
#pragma once

#include <string>
#include <vector>

namespace priorlab {

struct ProgressLine {
  std::string label;  // "train seed=0"
  std::string progress_file;
};

class ProgressDisplay {
 public:
  explicit ProgressDisplay(bool quiet);
  // Prints a line that stays (a stage started or ended).
  void message(const std::string& text);
  // Redraws the live lines (terminal) or prints them every 30 s (not a terminal).
  void update(const std::vector<ProgressLine>& running);
  void finish();

 private:
  std::string describe(const ProgressLine& line) const;
  bool tty_;
  bool quiet_;
  int drawn_ = 0;
  double last_plain_ = 0;
};

std::string format_duration(double seconds);

}  // namespace priorlab
