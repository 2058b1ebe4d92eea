#pragma once
// Runs the `incline` binary as a user would (through the shell) for the CLI tests, capturing
// its exit code, stdout and stderr. Not real-time safe (test code only).

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <sys/wait.h>

namespace incline::testing {

struct CliRun {
  int exit_code = -1;  ///< -1 when the command did not exit normally (a signal)
  std::string out;
  std::string err;
};

/// The whole file as bytes ("" when it cannot be read).
inline std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// Runs `command` (a shell command line) with stdout and stderr sent to files in `dir`.
inline CliRun run_cli(const std::string& command, const std::filesystem::path& dir) {
  const std::string out = (dir / "stdout.txt").string();
  const std::string err = (dir / "stderr.txt").string();
  const std::string cmd = command + " >" + out + " 2>" + err;
  const int status = std::system(cmd.c_str());
  CliRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

}  // namespace incline::testing
