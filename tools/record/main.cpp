// chorus-record: records the actor's streams from a DDS domain into MCAP files.
#include <CLI/CLI.hpp>

#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "recorder.hpp"
#include "chorus/app/support.hpp"

int main(int argc, char** argv) {
  chorus::record::RecorderConfig config;
  config.profiles = chorus::dds::default_profiles_file();
  std::string log_level = "info";
  CLI::App app{"chorus recorder: writes the actor's DDS streams (transitions, EnvSpec, EndOfStream, params, "
               "statuses) to MCAP files, each sample's CDR payload as sent.",
               "chorus-record"};
  app.add_option("--domain", config.domain, "DDS domain id, 0..232")->capture_default_str();
  app.add_option("--out", config.out, "directory of the MCAP files (created)")->required();
  app.add_option("--compression", config.compression, "chunk compression: zstd | lz4 | none")->capture_default_str();
  app.add_option("--split-size", config.split_size_mb, "start a new file past this many MB (0: never)")
      ->capture_default_str();
  app.add_option("--split-seconds", config.split_seconds, "start a new file after this many seconds (0: never)")
      ->capture_default_str();
  app.add_option("--chunk-size", config.chunk_kb, "uncompressed chunk size in KB")->capture_default_str();
  app.add_flag("--until-end", config.until_end,
               "exit 0 once the actor's EndOfStream and every transition before it are on disk");
  app.add_option("--profiles", config.profiles, "Fast DDS XML profiles file")->capture_default_str();
  app.add_option("--system", config.system, "record this system's topics (empty: the unnamed system)");
  app.add_option("--wait-timeout", config.wait_timeout, "seconds to wait for an actor, exit 3 after (0: forever)")
      ->capture_default_str();
  app.add_option("--status-period", config.status_period, "seconds between status lines on stderr")
      ->capture_default_str();
  app.add_option("--flush-every", config.flush_seconds, "close the open chunk at least every S seconds")
      ->capture_default_str();
  app.add_option("--end-grace", config.end_grace, "realtime + --until-end: seconds without data after the end")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  return chorus::run_cli(app, argc, argv, [&] {
    chorus::app::configure_logging(log_level, "record");
    chorus::record::Recorder recorder(config);
    chorus::app::prepare_output_dir("--out", config.out);
    return chorus::app::run_until_signalled(recorder);
  });
}
