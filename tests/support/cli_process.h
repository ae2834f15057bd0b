// The priorlab executable run as a user runs it, for the end-to-end tests (a target that includes
// this defines PRIORLAB_EXE, the built binary).
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

namespace priorlab::testkit {

struct CliResult {
  int code;
  std::string output;  // stdout and stderr together
};

// `priorlab ARGS` through the shell (ARGS as one string), waited for.
inline CliResult run_cli(const std::string& args) {
  std::string command = std::string(PRIORLAB_EXE) + " " + args + " 2>&1";
  std::FILE* pipe = ::popen(command.c_str(), "r");
  std::string out;
  std::array<char, 512> buf{};
  while (std::fgets(buf.data(), buf.size(), pipe)) out += buf.data();
  int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status), out};
}

// `priorlab ARGS` started in the background, its stdout and stderr into `log`; its pid.
inline pid_t spawn_cli(const std::vector<std::string>& args, const std::string& log) {
  pid_t pid = ::fork();
  if (pid == 0) {
    std::FILE* f = std::freopen(log.c_str(), "w", stderr);
    (void)f;
    ::dup2(2, 1);
    std::vector<char*> argv{const_cast<char*>(PRIORLAB_EXE)};
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    ::execv(PRIORLAB_EXE, argv.data());
    ::_exit(127);
  }
  return pid;
}

}  // namespace priorlab::testkit
