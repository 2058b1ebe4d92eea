// incline: one binary, subcommands (../shared/spec/cli.md). The command table is generated
// from core/app/cmd_*.cpp (see command.h).

#include <cstdio>
#include <exception>
#include <vector>

#include <CLI/CLI.hpp>

#include "core/app/command.h"

namespace incline::core::app {
#define INCLINE_COMMAND(name) Command register_##name(CLI::App& parent);
#include "incline_commands.inc"
#undef INCLINE_COMMAND
}  // namespace incline::core::app

int main(int argc, char** argv) {
  using namespace incline::core::app;
  CLI::App app{"incline: navigation controller for a wheeled robot in buildings with ramps"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "incline 0.1.0");
  std::vector<Command> commands;
#define INCLINE_COMMAND(name) commands.push_back(register_##name(app));
#include "incline_commands.inc"
#undef INCLINE_COMMAND
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitBadInput;
  }
  for (const auto& c : commands) {
    if (c.sub == nullptr || !c.sub->parsed()) continue;
    try {
      return c.run();
    } catch (const InputError& e) {
      std::fprintf(stderr, "incline %s: %s\n", c.sub->get_name().c_str(), e.what());
      return kExitBadInput;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "incline %s: failed: %s\n", c.sub->get_name().c_str(), e.what());
      return kExitFailed;
    }
  }
  return kExitBadInput;
}
