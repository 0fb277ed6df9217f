#include <iostream>

#include "actor_service.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/app/support.hpp"

int main(int argc, char** argv) {
  chorus::ActorConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  bool dump_config = false;
  std::string log_level = "info";

  CLI::App app{"chorus behavior actor: steps the environment and publishes its transitions over DDS.", "chorus-actor"};
  chorus::add_env_flags(app, config.env);
  app.add_option("--behavior", config.behavior, "behavior schedule: switching | fixed | task:NAME")
      ->capture_default_str();
  app.add_option("--switch-every", config.switch_every, "steps per task of the switching schedule")
      ->capture_default_str();
  app.add_option("--flow", config.flow, "lossless (wait for the slowest learner) | realtime (never block)")
      ->capture_default_str();
  app.add_option("--batch", config.batch, "steps per published batch, 1..100000")->capture_default_str();
  app.add_option("--steps", config.steps, "steps to take (0 = until stopped)")->capture_default_str();
  chorus::add_dds_flags(app, config.dds);
  app.add_option("--seed", config.seed, "run seed (reproduces trial 0 of chorus-experiment --seed)")
      ->capture_default_str();
  app.add_option("--wait-learners", config.wait_learners, "start once N learners are matched and have published")
      ->capture_default_str();
  app.add_option("--rate", config.rate, "steps per second, paced like a robot (0 = full speed)")->capture_default_str();
  app.add_option("--max-lag", config.max_lag,
                 "lossless: wait while a task's parameters are older than N steps (0 = off)")
      ->capture_default_str();
  app.add_option("--gamma", config.gamma, "discount announced to learners (their default), [0, 1)")
      ->capture_default_str();
  app.add_option("--actor-id", config.actor_id, "actor id (0 = derived from host, process and time)");
  app.add_option("--out", config.out, "directory for actor.json (run summary) at exit");
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  app.add_flag("--dump-config", dump_config, "print the resolved configuration as JSON and exit");

  return chorus::run_cli(app, argc, argv, [&] {
    chorus::app::configure_logging(log_level, "actor");
    chorus::ActorService service(config);
    if (dump_config) {
      std::cout << config.to_json() << '\n';
      return 0;
    }
    chorus::app::prepare_output_dir("--out", config.out);  // fails now, not at the end
    return chorus::app::run_until_signalled(service);
  });
}
