#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "bench_learner.hpp"
#include "chorus/cli_options.hpp"
#ifdef CHORUS_HAVE_BULLET
#include <chrono>

#include "chorus/crawler.hpp"
#endif

namespace {

void print_learner(const char* label, const chorus::bench::LearnerBenchResult& r) {
  std::printf("learner %s, %zu params: %.2f M updates/s; reference loops %.2f M/s; ratio %.2fx; ", label, r.params,
              r.updates_per_s / 1e6, r.reference_updates_per_s / 1e6, r.updates_per_s / r.reference_updates_per_s);
  if (std::isfinite(r.max_theta_difference))
    std::printf("|theta[0] - reference| = %.2g\n", r.max_theta_difference);
  else
    std::printf("the unguarded reference became non-finite\n");
}

std::string supported_cases() {
#ifdef CHORUS_HAVE_BULLET
  return "learner, crawler";
#else
  return "learner";
#endif
}

}  // namespace

int main(int argc, char** argv) {
  std::string cases = "learner";
  std::string json_path;
  std::size_t steps = 2000000;
  int repeats = 5;
  CLI::App app{"chorus benchmarks, each case measured side by side in one run.", "chorus-bench"};
  std::size_t crawler_steps = 4000;
  app.add_option("--cases", cases, "comma-separated: " + supported_cases())->capture_default_str();
  app.add_option("--crawler-steps", crawler_steps, "crawler: environment steps per timed run (learner: 50x)")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app.add_option("--steps", steps, "learner: updates per timed run")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--repeats", repeats, "timed runs per measurement (best kept)")->capture_default_str()->check(CLI::PositiveNumber);
  app.add_option("--json", json_path, "also write the results as JSON to this file");

  return chorus::run_cli(app, argc, argv, [&] {
    nlohmann::json out;
    for (const std::string& name : chorus::split_commas(cases)) {
      if (name == "learner") {
        chorus::LearnerOptions options;
        const std::string text = chorus::load_env_config({});
        const auto policy = chorus::make_policy("maze", text);
        const chorus::TransitionBatch stream = chorus::bench::record_stream("maze", text, *policy, steps, 1);
        const auto r = chorus::bench::bench_learner(*policy, stream, options, repeats);
        print_learner("maze (tabular softmax)", r);
        out["learner_maze_updates_per_s"] = r.updates_per_s;
        out["learner_maze_reference_updates_per_s"] = r.reference_updates_per_s;
        out["learner_maze_reference_ratio"] = r.updates_per_s / r.reference_updates_per_s;
#ifdef CHORUS_HAVE_BULLET
        chorus::EnvOptions crawler;
        crawler.env = "crawler";
        crawler.features = "grid";
        const std::string crawler_text = chorus::load_env_config(crawler);
        const auto gaussian = chorus::make_policy("crawler", crawler_text);
        // Physics is slow: record a shorter stream and replay it 50 times.
        const chorus::TransitionBatch recorded =
            chorus::bench::record_stream("crawler", crawler_text, *gaussian, crawler_steps, 1);
        chorus::TransitionBatch replayed = recorded;
        for (int copy = 1; copy < 50; ++copy) chorus::append_steps(replayed, recorded, 0, recorded.size());
        chorus::LearnerOptions crawler_options;
        crawler_options.alpha = 0.02;
        const auto c = chorus::bench::bench_learner(*gaussian, replayed, crawler_options, repeats);
        print_learner("crawler (Gaussian, grid features)", c);
        out["learner_crawler_updates_per_s"] = c.updates_per_s;
        out["learner_crawler_reference_updates_per_s"] = c.reference_updates_per_s;
        out["learner_crawler_reference_ratio"] = c.updates_per_s / c.reference_updates_per_s;
#endif
#ifdef CHORUS_HAVE_BULLET
      } else if (name == "crawler") {
        chorus::EnvOptions crawler;
        crawler.env = "crawler";
        const std::string text = chorus::load_env_config(crawler);
        const chorus::CrawlerConfig config = chorus::CrawlerConfig::parse(text, "crawler");
        chorus::CrawlerEnvironment env(config, 1);
        chorus::Rng rng(2);
        double action[2], rewards[2];
        const std::uint64_t physics_before = env.physics_steps();
        const auto start = std::chrono::steady_clock::now();
        for (std::size_t i = 0; i < crawler_steps; ++i) {
          action[0] = rng.uniform();
          action[1] = rng.uniform();
          env.step(action, rewards);
        }
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        const double substeps =
            static_cast<double>(env.physics_steps() - physics_before) / static_cast<double>(crawler_steps);
        std::printf("crawler: %.0f environment steps/s, %.1f physics substeps per step (%.0f substeps/s), uniform random commands\n",
                    static_cast<double>(crawler_steps) / seconds, substeps,
                    substeps * static_cast<double>(crawler_steps) / seconds);
        out["crawler_env_steps_per_s"] = static_cast<double>(crawler_steps) / seconds;
        out["crawler_substeps_per_step"] = substeps;
#endif
      } else {
        throw chorus::InputError("unknown case '" + name + "' (expected one of: " + supported_cases() + ")");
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
