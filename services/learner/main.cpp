#include <iostream>

#include "chorus/dds/bus.hpp"
#include "learner_service.hpp"
#include "chorus/app/support.hpp"

int main(int argc, char** argv) {
  chorus::LearnerConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  bool dump_config = false;
  std::string log_level = "info";

  CLI::App app{"chorus task learner: learns one task, or several behind one reader, from an actor's transition "
               "stream over DDS.",
               "chorus-learner"};
  chorus::add_config_flags(app, config);
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  app.add_flag("--dump-config", dump_config, "print the resolved configuration as JSON and exit");

  return chorus::run_cli(app, argc, argv, [&] {
    chorus::app::configure_logging(log_level, "learner " + config.label());
    config.gamma_given = app.count("--gamma") > 0;
    chorus::LearnerService service(config);
    if (dump_config) {
      std::cout << config.to_json() << '\n';
      return 0;
    }
    chorus::app::prepare_output_dir("--out", config.out);  // fails now, not at the end
    return chorus::app::run_until_signalled(service);
  });
}
