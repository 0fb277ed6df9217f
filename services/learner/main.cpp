#include "chorus/dds/bus.hpp"
#include "chorus/service_main.hpp"
#include "learner_service.hpp"

int main(int argc, char** argv) {
  chorus::LearnerConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  CLI::App app{"chorus task learner: learns one task from an actor's transition stream over DDS.", "chorus-learner"};
  return chorus::run_service_main<chorus::LearnerService>(
      app, argc, argv, config, [](const chorus::LearnerConfig& c) { return "learner " + c.task; },
      [&config](const CLI::App& parsed) { config.gamma_given = parsed.count("--gamma") > 0; });
}
