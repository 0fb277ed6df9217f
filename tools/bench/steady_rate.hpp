#pragma once
#include <algorithm>
#include <cstdint>

#include "child_process.hpp"
#include "chorus/actor.hpp"
#include "chorus/app/timing.hpp"

namespace chorus::bench {

/// One batch of `batch` steps of `actor` into `b`, validated and learned by every learner of
/// `team` (Learners or FleetLearners): the in-process equivalents' unit of work.
template <class Team>
void step_and_learn(BehaviorActor& actor, TransitionBatch& b, std::uint32_t batch, Team& team, const EnvShape& shape) {
  actor.begin_batch(b);
  for (std::uint32_t i = 0; i < batch; ++i) actor.step(b);
  for (auto& learner : team)
    if (learner.check(b, shape) == BatchProblem::kOk) learner.consume_steps(b, 0, b.size());
}

/// Steps per second of `run_batch(n)` (the n-th batch of `batch` steps, made and learned in
/// process), over `seconds` after `warmup_s`. The clock is read every ~4096 steps, so it costs
/// nothing at batch 1 either; check_interrupted() at each reading.
template <class RunBatch>
double steady_steps_per_s(std::uint32_t batch, double warmup_s, double seconds, RunBatch&& run_batch) {
  const auto start = app::Clock::now();
  app::Clock::time_point measured_from{};
  std::uint64_t measured_steps = 0;
  bool measuring = false;
  const std::uint32_t batches_per_check = std::max<std::uint32_t>(1, 4096 / batch);
  for (std::uint64_t n = 0;; ++n) {
    run_batch(n);
    if (measuring) measured_steps += batch;
    if (n % batches_per_check != 0) continue;
    check_interrupted();
    if (!measuring && app::seconds_since(start) >= warmup_s) {
      measuring = true;
      measured_from = app::Clock::now();
    } else if (measuring && app::seconds_since(measured_from) >= seconds) {
      return static_cast<double>(measured_steps) / app::seconds_since(measured_from);
    }
  }
}

}  // namespace chorus::bench
