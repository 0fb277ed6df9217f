#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "chorus/actor.hpp"
#include "chorus/registry.hpp"
#include "chorus/transition.hpp"
#include "policy_test_support.hpp"

namespace chorus::test {

/// `steps` maze transitions of behavior `schedule` (switching every 50 steps) over random
/// task parameters, environment seed `seed`, actions `seed + 1`.
inline TransitionBatch maze_stream(int steps, std::uint64_t seed, const char* schedule) {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  BehaviorActor actor(make_environment("maze", text, seed), *policy, BehaviorSchedule::parse(schedule, 50), seed + 1);
  std::vector<std::vector<double>> thetas;
  for (std::size_t k = 0; k < 4; ++k) thetas.push_back(random_theta(policy->num_params(), seed + 10 + k, 1.0));
  for (std::size_t k = 0; k < 4; ++k) actor.set_params(k, thetas[k].data(), 1);
  TransitionBatch stream;
  actor.begin_batch(stream);
  for (int i = 0; i < steps; ++i) actor.step(stream);
  return stream;
}

/// Steps [begin, end) of `all` as a batch of their own (sequence numbers kept).
inline TransitionBatch slice(const TransitionBatch& all, std::size_t begin, std::size_t end) {
  TransitionBatch out = all;
  out.clear(all.first_seq + begin);
  append_steps(out, all, begin, end);
  return out;
}

}  // namespace chorus::test
