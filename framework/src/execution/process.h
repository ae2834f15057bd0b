// The programs priorlab starts itself (gnuplot, git, sbatch, squeue) get an argument vector,
// never a command line: there is no shell between priorlab and them, so no string from a
// manifest, a ledger or a path can become a command on the way (docs/security.md). The runner's
// stage processes are started the same way (runner.cpp).
#pragma once

#include <string>
#include <vector>

namespace priorlab {

// The executable `program` names: itself when it has a '/' (a path), else the first PATH entry
// (default /usr/local/bin:/usr/bin:/bin) holding an executable file of that name; empty when
// there is none. Empty and relative PATH entries are skipped: the working folder, which may be
// someone else's checkout, is never searched.
std::string find_program(const std::string& program);

// Where the program's standard error goes.
enum class StderrTo { discard, capture, file };

struct ProcessOptions {
  StderrTo stderr_to = StderrTo::discard;
  std::string stderr_file;  // StderrTo::file: created or truncated
};

struct ProcessResult {
  int exit_code = -1;    // the exit status; 128 + N when signal N ended it; -1 when it never started
  std::string out, err;  // its standard output; its standard error when captured
  std::string failure;   // why it never started ("'gnuplot' is not on PATH", an errno text)
  bool ok() const { return exit_code == 0; }
};

// Runs argv[0] (found by find_program) with exactly these arguments, standard input from
// /dev/null and no file descriptor of ours but the pipes, and waits for it.
ProcessResult run_process(const std::vector<std::string>& argv, const ProcessOptions& options = {});

// Text from a file, a program or a manifest made safe to print on one line: control characters
// (newlines, escape sequences that would drive a terminal) become spaces, and text past `max`
// bytes becomes "...".
std::string one_line(const std::string& text, std::size_t max = 200);

}  // namespace priorlab
