// `incline run --config FILE`: the service (what systemd starts; ../shared/spec/cli.md,
// config/incline.service). See core/controller/service_run.h.

#include <cstdio>
#include <memory>
#include <string>

#include "core/app/command.h"
#include "core/controller/service_run.h"
#include "core/service/config.h"

namespace incline::core::app {
namespace {

struct RunArgs {
  std::string config;
};

int run_run(const RunArgs& a) {
  auto c = service::load_config(a.config);
  if (!c) throw InputError(c.error());
  return controller::run_service(c->config);
}

}  // namespace

Command register_run(CLI::App& parent) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* sub = parent.add_subcommand(
      "run",
      "The service: the control loop on the robot (mode: hardware) or against the "
      "simulator in real time (mode: loopback); goals and status on the control socket");
  sub->add_option("--config", a->config, "Configuration file (config/incline.yaml)")->required();
  return {sub, [a] { return run_run(*a); }};
}

}  // namespace incline::core::app
