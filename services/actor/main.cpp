#include "actor_service.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/service_main.hpp"

int main(int argc, char** argv) {
  chorus::ActorConfig config;
  config.dds.profiles = chorus::dds::default_profiles_file();
  CLI::App app{"chorus behavior actor: steps the environment and publishes its transitions over DDS.", "chorus-actor"};
  return chorus::run_service_main<chorus::ActorService>(
      app, argc, argv, config, [](const chorus::ActorConfig&) { return std::string("actor"); },
      [&config](const CLI::App& parsed) { config.apply_preset(parsed); });
}
