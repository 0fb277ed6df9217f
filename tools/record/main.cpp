// chorus-record: records the actor's streams from a DDS domain into MCAP files.
#include <CLI/CLI.hpp>

#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "recorder.hpp"
#include "chorus/app/support.hpp"

int main(int argc, char** argv) {
  chorus::record::RecorderConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  std::string log_level = "info";
  CLI::App app{"chorus recorder: writes the actor's DDS streams (transitions, EnvSpec, EndOfStream, params, "
               "statuses) to MCAP files, each sample's CDR payload as sent.",
               "chorus-record"};
  chorus::add_config_flags(app, config);
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  return chorus::run_cli(app, argc, argv, [&] {
    chorus::app::configure_logging(log_level, "record");
    chorus::record::Recorder recorder(config);
    chorus::app::prepare_output_dir("--out", config.out);
    return chorus::app::run_until_signalled(recorder);
  });
}
