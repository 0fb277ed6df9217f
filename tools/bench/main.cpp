#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench_learner.hpp"
#include "chorus/cli_options.hpp"

namespace {

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  std::string cases = "learner";
  std::string json_path;
  std::size_t steps = 2000000;
  int repeats = 5;
  CLI::App app{"chorus benchmarks, each case measured side by side in one run.", "chorus-bench"};
  app.add_option("--cases", cases, "comma-separated: learner")->capture_default_str();
  app.add_option("--steps", steps, "learner: updates per timed run")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "timed runs per measurement (best kept)")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the results as JSON to this file");

  return chorus::run_cli(app, argc, argv, [&] {
    nlohmann::json out;
    for (const std::string& name : split_commas(cases)) {
      if (name == "learner") {
        chorus::LearnerOptions options;
        const std::string text = chorus::load_env_config({});
        const auto policy = chorus::make_policy("maze", text);
        const chorus::TransitionBatch stream = chorus::bench::record_stream("maze", text, *policy, steps, 1);
        const auto r = chorus::bench::bench_learner(*policy, stream, options, repeats);
        std::printf("learner maze (tabular softmax, %zu params): %.2f M updates/s; reference loops %.2f M/s; ratio %.2fx; theta[0] differs by %.2g\n",
                    r.params, r.updates_per_s / 1e6, r.reference_updates_per_s / 1e6,
                    r.updates_per_s / r.reference_updates_per_s, r.max_theta_difference);
        out["learner_maze_updates_per_s"] = r.updates_per_s;
        out["learner_maze_reference_updates_per_s"] = r.reference_updates_per_s;
        out["learner_maze_reference_ratio"] = r.updates_per_s / r.reference_updates_per_s;
        out["learner_maze_theta_difference"] = r.max_theta_difference;
      } else {
        throw chorus::InputError("unknown case '" + name + "' (expected learner)");
      }
    }
    if (!json_path.empty()) {
      std::ofstream file(json_path);
      file << out.dump(2) << '\n';
      if (!file) throw chorus::InputError(json_path + ": cannot write");
    }
    return 0;
  });
}
