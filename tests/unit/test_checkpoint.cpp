#include <catch2/catch.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "chorus/actor.hpp"
#include "chorus/checkpoint.hpp"
#include "chorus/maze.hpp"
#include "chorus/registry.hpp"
#include "stream_test_support.hpp"

using namespace chorus;

namespace {

std::string temp_path(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / "chorus-unit-checkpoint";
  std::filesystem::create_directories(dir);
  return (dir / name).string();
}

TransitionBatch maze_stream(std::size_t steps, std::uint64_t seed) {
  const std::string text = load_env_config({});
  static const auto policy = make_policy("maze", text);
  BehaviorActor actor(make_environment("maze", text, seed), *policy, BehaviorSchedule::parse("fixed"), seed + 1);
  TransitionBatch batch;
  actor.begin_batch(batch);
  for (std::size_t i = 0; i < steps; ++i) actor.step(batch);
  return batch;
}

}  // namespace

using test::slice;

TEST_CASE("a learner resumed from a checkpoint continues bit for bit", "[checkpoint]") {
  const MazeLayout layout = MazeLayout::load(default_maze_path());
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  MazeEnvironment env(layout, 1);
  const TransitionBatch all = maze_stream(20000, 3);
  LearnerOptions options;
  options.baseline = BaselineKind::kAverage;  // so the baseline is part of the state too
  Learner original(policy, 1, 4, options);
  original.consume(slice(all, 0, 12000), env.shape());

  const std::string path = temp_path("resume.ckpt");
  save_checkpoint(path, {"goal1", options.describe(), 42, original.state()});
  const LearnerCheckpoint loaded = load_checkpoint(path);
  CHECK(loaded.task == "goal1");
  CHECK(loaded.param_version == 42);
  CHECK(loaded.variant == options.describe());
  Learner resumed(policy, 1, 4, options);
  resumed.restore(loaded.state);
  CHECK(resumed.theta() == original.theta());
  CHECK(resumed.next_seq() == 12000);

  original.consume(slice(all, 12000, 20000), env.shape());
  resumed.consume(slice(all, 12000, 20000), env.shape());
  CHECK(resumed.theta() == original.theta());
  CHECK(resumed.trace() == original.trace());
  CHECK(resumed.counters().steps_trained == 20000);
  CHECK(resumed.counters().gaps == 0);
  CHECK_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST_CASE("corrupt, truncated or foreign checkpoints are refused, never half-loaded", "[checkpoint]") {
  const TabularSoftmaxPolicy policy(24, 4);
  Learner learner(policy, 0, 4, LearnerOptions{});
  const std::string path = temp_path("corrupt.ckpt");
  save_checkpoint(path, {"goal0", "v", 1, learner.state()});
  std::string bytes;
  {
    std::ifstream in(path, std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  auto write = [&](const std::string& content) {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out << content;
  };
  SECTION("one flipped byte in the body") {
    std::string altered = bytes;
    altered[altered.size() - 10] ^= 0x01;
    write(altered);
    CHECK_THROWS_WITH(load_checkpoint(path), Catch::Contains("checksum mismatch"));
  }
  SECTION("truncated") {
    write(bytes.substr(0, bytes.size() - 20));
    CHECK_THROWS_WITH(load_checkpoint(path), Catch::Contains("truncated"));
  }
  SECTION("not a checkpoint") {
    write("hello\n");
    CHECK_THROWS_WITH(load_checkpoint(path), Catch::Contains("not a chorus learner checkpoint"));
  }
  SECTION("missing") {
    std::filesystem::remove(path);
    CHECK_THROWS_AS(load_checkpoint(path), InputError);
  }
  SECTION("a state for another policy shape") {
    const TabularSoftmaxPolicy other(10, 4);
    Learner small(other, 0, 4, LearnerOptions{});
    CHECK_THROWS_AS(small.restore(learner.state()), InputError);
  }
}
