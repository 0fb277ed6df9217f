#include <chrono>
#include <cstdio>
#include <iostream>
#include <mutex>
#include <sstream>

#include "chorus/cli_options.hpp"
#include "chorus/experiment.hpp"

namespace {

/// Rate-limited single-line progress on stderr.
class ProgressLine {
 public:
  void update(std::uint64_t done, std::uint64_t total) {
    const std::lock_guard<std::mutex> lock(mutex_);
    const auto now = std::chrono::steady_clock::now();
    if (done < total && now - last_ < std::chrono::milliseconds(500)) return;
    last_ = now;
    const double seconds = std::chrono::duration<double>(now - start_).count();
    const double rate = seconds > 0 ? static_cast<double>(done) / seconds : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total - done) / rate : 0.0;
    char speed[32];
    if (rate >= 1e5)
      std::snprintf(speed, sizeof speed, "%.2f M steps/s", rate / 1e6);
    else
      std::snprintf(speed, sizeof speed, "%.0f steps/s", rate);
    std::fprintf(stderr, "\rchorus-experiment: %llu/%llu steps (%.0f%%), %s, ETA %.0f s   ",
                 static_cast<unsigned long long>(done), static_cast<unsigned long long>(total),
                 100.0 * static_cast<double>(done) / static_cast<double>(total), speed, eta);
    if (done >= total) std::fprintf(stderr, "\n");
  }

 private:
  std::mutex mutex_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  std::chrono::steady_clock::time_point last_{};
};

}  // namespace

int main(int argc, char** argv) {
  chorus::ExperimentConfig config;
  chorus::LearnerFlags learner_flags;
  bool dump_config = false;
  bool quiet = false;

  CLI::App app{"In-process chorus experiment: one behavior actor, one learner per task (paper Figures 3, 5, 6).",
               "chorus-experiment"};
  chorus::add_config_flags(app, config);
  chorus::add_learner_flags(app, learner_flags);
  app.add_flag("--dump-config", dump_config, "print the resolved configuration as JSON and exit");
  app.add_flag("--quiet", quiet, "no progress line");

  return chorus::run_cli(app, argc, argv, [&] {
    config.resolve_preset(learner_flags.preset, learner_flags.given, learner_flags.task_settings,
                            chorus::given_field_keys(app, config.spread));
    config.validate();
    if (dump_config) {
      std::cout << chorus::config_json(config) << '\n';
      return 0;
    }
    std::cerr << "chorus-experiment: " << config.env.env << ", methods " << chorus::join_commas(config.methods) << ", " << config.trials
              << " trials x " << config.steps << " steps, learner " << config.learner.describe() << '\n';
    for (const auto& [task, options] : config.task_learner)
      std::cerr << "chorus-experiment: task " << task << "'s learner " << options.describe() << '\n';
    ProgressLine progress;
    chorus::run_experiment(config, [&](std::uint64_t done, std::uint64_t total) {
      if (!quiet) progress.update(done, total);
    });
    std::cerr << "chorus-experiment: wrote " << config.out_dir << "/curves.csv, summary.json, final_params.json"
              << (config.stream_csv.empty() ? "" : ", stream_METHOD_trialK.csv for trials " + chorus::join_commas(config.stream_csv))
              << '\n';
    return 0;
  });
}
