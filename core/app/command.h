#pragma once
// How a subcommand of the `incline` binary plugs in. Each core/app/cmd_<name>.cpp defines
//
//   incline::core::app::Command incline::core::app::register_<name>(CLI::App& parent);
//
// which adds its CLI11 subcommand to `parent` and returns the function to run when it was
// chosen. CMake finds every cmd_*.cpp and generates the table main.cpp walks, so adding a
// command touches no shared file. Exit codes (../shared/spec/cli.md): 0 success, 2 bad
// arguments or bad input files (throw InputError with a one-line reason naming the file or
// field), 1 a run that failed.

#include <functional>
#include <stdexcept>
#include <string>

#include <CLI/CLI.hpp>

namespace incline::core::app {

struct Command {
  CLI::App* sub = nullptr;
  std::function<int()> run;
};

/// Bad arguments or a bad input file: main prints "incline <cmd>: <what>" and exits 2.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailed = 1;
inline constexpr int kExitBadInput = 2;

}  // namespace incline::core::app
