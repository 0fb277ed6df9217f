#pragma once
// The main() every service process shares: flags, logging, --dump-config, the output check
// and the run until the end or a stop signal.
#include <CLI/CLI.hpp>
#include <functional>
#include <iostream>
#include <string>

#include "chorus/app/support.hpp"
#include "chorus/cli_options.hpp"

namespace chorus {

/// The main() of a service (chorus-actor, chorus-learner): the flags of Config's field list
/// plus --log-level and --dump-config; then logging as who(config) (a string), `Service service(config)`
/// (which validates it) and, with --dump-config, config.to_json() on stdout. Otherwise the --out
/// directory is checked now (not at the end) and the service runs until it ends or
/// SIGINT/SIGTERM. `after_parse(app)`, when given, reads the parsed flags first (which were
/// given). Returns the exit code.
template <class Service, class Config, class Who>
int run_service_main(CLI::App& app, int argc, char** argv, Config& config, const Who& who,
                     const std::function<void(const CLI::App&)>& after_parse = nullptr) {
  std::string log_level = "info";
  bool dump_config = false;
  add_config_flags(app, config);
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  app.add_flag("--dump-config", dump_config, "print the resolved configuration as JSON and exit");
  return run_cli(app, argc, argv, [&] {
    app::configure_logging(log_level, who(config));
    if (after_parse) after_parse(app);
    Service service(config);
    if (dump_config) {
      std::cout << config.to_json() << '\n';
      return 0;
    }
    app::prepare_output_dir("--out", config.out);  // fails now, not at the end
    return app::run_until_signalled(service);
  });
}

}  // namespace chorus
