#include <iostream>

#include "chorus/dds/bus.hpp"
#include "learner_service.hpp"
#include "chorus/app/support.hpp"

int main(int argc, char** argv) {
  chorus::LearnerConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  bool dump_config = false;
  std::string log_level = "info";

  CLI::App app{"chorus task learner: learns one task from an actor's transition stream over DDS.", "chorus-learner"};
  app.add_option("--task", config.task, "task to learn: a reward channel name of the actor's EnvSpec")->required();
  app.add_option("--mode", config.mode, "offpolicy (every transition, importance-weighted) | onpolicy")
      ->capture_default_str();
  chorus::add_learner_flags(app, config.learner);
  app.add_option("--publish-every", config.publish_every, "publish parameters every N consumed steps")
      ->capture_default_str();
  chorus::add_dds_flags(app, config.dds);
  app.add_option("--eval-every", config.eval_every, "evaluate the policy every M actor steps")->capture_default_str();
  app.add_option("--eval-steps", config.eval_steps, "crawler: steps of each evaluation rollout")->capture_default_str();
  app.add_option("--out", config.out, "directory for curves.csv and final_params.json");
  app.add_option("--wait-timeout", config.wait_timeout, "seconds to wait for an actor (exit 3 after)")
      ->capture_default_str();
  app.add_option("--end-grace", config.end_grace, "realtime: seconds without data after the end of stream")
      ->capture_default_str();
  app.add_option("--actor-id", config.actor_id, "follow only this actor (0 = the first one seen)");
  app.add_option("--checkpoint", config.checkpoint,
                 "learner checkpoint: resumed from when it exists, written every --checkpoint-every s and at exit");
  app.add_option("--ownership-strength", config.ownership_strength,
                 "hot standby: of the learners of one task, the actor follows the strongest live one, 0..2147483647")
      ->capture_default_str();
  app.add_option("--checkpoint-every", config.checkpoint_every, "seconds between checkpoints, > 0")
      ->capture_default_str();
  app.add_option("--log-level", log_level, "trace | debug | info | warn | error")->capture_default_str();
  app.add_flag("--dump-config", dump_config, "print the resolved configuration as JSON and exit");

  return chorus::run_cli(app, argc, argv, [&] {
    chorus::app::configure_logging(log_level, "learner " + config.task);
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
