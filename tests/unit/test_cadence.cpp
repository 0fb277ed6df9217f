#include <catch2/catch.hpp>

#include <string>
#include <vector>

#include "chorus/cadence.hpp"
#include "chorus/environment.hpp"

using namespace chorus;

namespace {

/// A stand-in learner: learns every step it is given (or none while refusing), and logs what
/// the cadence had it do.
struct FakeLearner {
  std::uint64_t next = 0;
  std::uint64_t batch_first = 0;
  bool refusing = false;
  std::vector<std::string> log;

  CadenceHooks hooks() {
    CadenceHooks h;
    h.learn = [this](std::size_t offset, std::size_t count) {
      log.push_back("learn " + std::to_string(batch_first + offset) + "+" + std::to_string(count));
      if (!refusing) next = batch_first + offset + count;
    };
    h.position = [this] { return next; };
    h.evaluate = [this](std::uint64_t step) { log.push_back("eval " + std::to_string(step)); };
    h.publish = [this] { log.push_back("publish " + std::to_string(next)); };
    return h;
  }
  void feed(LearnerCadence& cadence, StreamId stream, std::uint64_t first, std::size_t size) {
    batch_first = first;
    cadence.feed(stream, first, size);
  }
};

const StreamId kStreamA{7, 1};

}  // namespace

TEST_CASE("the cadence splits a batch at every evaluation and publication boundary", "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(4, 6, learner.hooks());
  learner.feed(cadence, kStreamA, 0, 10);
  const std::vector<std::string> expected{"eval 0",      "learn 0+4", "eval 4",      "learn 4+2", "publish 6",
                                          "learn 6+2", "eval 8",    "learn 8+2"};
  CHECK(learner.log == expected);
  CHECK(cadence.next_evaluation() == 12);
  CHECK(cadence.next_publication() == 12);
}

TEST_CASE("an evaluation and a publication at one step: evaluation first, one split", "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(3, 3, learner.hooks());
  learner.feed(cadence, kStreamA, 0, 4);
  const std::vector<std::string> expected{"eval 0", "learn 0+3", "eval 3", "publish 3", "learn 3+1"};
  CHECK(learner.log == expected);
}

TEST_CASE("boundaries lost in a gap are caught up once, at the first of them", "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(4, 5, learner.hooks());
  learner.feed(cadence, kStreamA, 0, 3);
  learner.log.clear();
  learner.feed(cadence, kStreamA, 10, 3);  // steps 3..9 lost: boundaries 4, 8 and 5 fall in the gap
  const std::vector<std::string> expected{"eval 4", "publish 3", "learn 10+2", "eval 12", "learn 12+1"};
  CHECK(learner.log == expected);
  CHECK(cadence.next_evaluation() == 16);
  CHECK(cadence.next_publication() == 15);
}

TEST_CASE("an evaluation boundary inside a refused batch is skipped: theta never stood there", "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(4, LearnerCadence::kNever, learner.hooks());
  learner.feed(cadence, kStreamA, 0, 2);
  learner.refusing = true;
  learner.log.clear();
  learner.feed(cadence, kStreamA, 2, 4);  // crosses 4, but nothing is learned
  CHECK(learner.log == std::vector<std::string>{"learn 2+2", "learn 4+2"});
  learner.refusing = false;
  learner.log.clear();
  learner.feed(cadence, kStreamA, 6, 4);
  CHECK(learner.log == std::vector<std::string>{"learn 6+2", "eval 8", "learn 8+2"});
}

TEST_CASE("a new stream restarts the boundaries after its first step, without a second start evaluation",
          "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(4, 10, learner.hooks());
  learner.feed(cadence, kStreamA, 0, 6);
  learner.log.clear();
  const StreamId restarted{7, 2};  // the same actor, a new epoch: its stream starts again at 0
  learner.next = 0;
  learner.feed(cadence, restarted, 0, 5);
  CHECK(learner.log == std::vector<std::string>{"learn 0+4", "eval 4", "learn 4+1"});
  CHECK(cadence.stream() == restarted);
  learner.log.clear();
  const StreamId replacement{9, 1};  // another actor, joined at step 100 of its stream
  learner.next = 100;
  learner.feed(cadence, replacement, 100, 3);
  CHECK(learner.log == std::vector<std::string>{"learn 100+3"});
  CHECK(cadence.next_evaluation() == 104);
  CHECK(cadence.next_publication() == 110);
}

TEST_CASE("the final evaluation is at the learner's position unless the last one was there", "[cadence]") {
  FakeLearner learner;
  LearnerCadence cadence(4, LearnerCadence::kNever, learner.hooks());
  cadence.finish();
  CHECK(learner.log.empty());  // nothing before the first batch
  learner.feed(cadence, kStreamA, 0, 8);
  learner.log.clear();
  cadence.finish();
  CHECK(learner.log.empty());  // evaluated at 8 already
  learner.feed(cadence, kStreamA, 8, 3);
  learner.log.clear();
  cadence.finish();
  CHECK(learner.log == std::vector<std::string>{"eval 11"});
  CHECK(cadence.last_evaluation() == 11u);
}

TEST_CASE("one step at a time and whole batches give the same evaluations", "[cadence]") {
  FakeLearner stepwise, batched;
  LearnerCadence one(3, LearnerCadence::kNever, stepwise.hooks());
  LearnerCadence many(3, LearnerCadence::kNever, batched.hooks());
  one.begin(kStreamA, 0);
  for (std::uint64_t t = 0; t < 10; ++t) stepwise.feed(one, kStreamA, t, 1);
  batched.feed(many, kStreamA, 0, 4);
  batched.feed(many, kStreamA, 4, 6);
  one.finish();
  many.finish();
  auto evaluations = [](const std::vector<std::string>& log) {
    std::vector<std::string> out;
    for (const std::string& line : log)
      if (line.rfind("eval", 0) == 0) out.push_back(line);
    return out;
  };
  CHECK(evaluations(stepwise.log) == std::vector<std::string>{"eval 0", "eval 3", "eval 6", "eval 9", "eval 10"});
  CHECK(evaluations(batched.log) == evaluations(stepwise.log));
}

TEST_CASE("a cadence without evaluation period is refused", "[cadence]") {
  FakeLearner learner;
  CHECK_THROWS_AS(LearnerCadence(0, 1, learner.hooks()), InputError);
}
