#include "chorus/cadence.hpp"

#include <algorithm>
#include <utility>

#include "chorus/environment.hpp"

namespace chorus {

LearnerCadence::LearnerCadence(std::uint64_t eval_every, std::uint64_t publish_every, CadenceHooks hooks)
    : eval_every_(eval_every), publish_every_(publish_every), hooks_(std::move(hooks)) {
  if (eval_every_ == 0) throw InputError("the evaluation period is 0 (expected >= 1 steps)");
}

std::uint64_t LearnerCadence::next_multiple(std::uint64_t x, std::uint64_t every) const {
  return every == kNever ? kFar : (x / every + 1) * every;
}

void LearnerCadence::evaluate(std::uint64_t step) {
  hooks_.evaluate(step);
  last_evaluation_ = step;
}

void LearnerCadence::publish() {
  if (hooks_.publish) hooks_.publish();
}

void LearnerCadence::begin(StreamId stream, std::uint64_t first_seq) {
  if (!started_) evaluate(first_seq);
  started_ = true;
  stream_ = stream;
  next_eval_ = next_multiple(first_seq, eval_every_);
  next_publish_ = next_multiple(first_seq, publish_every_);
}

void LearnerCadence::catch_up(std::uint64_t first_seq) {
  if (next_eval_ <= first_seq) {
    evaluate(next_eval_);
    next_eval_ = next_multiple(first_seq, eval_every_);
  }
  if (next_publish_ <= first_seq) {
    publish();
    next_publish_ = next_multiple(first_seq, publish_every_);
  }
}

void LearnerCadence::feed(StreamId stream, std::uint64_t first_seq, std::size_t size) {
  if (!started_ || stream != stream_) begin(stream, first_seq);
  catch_up(first_seq);
  const std::uint64_t end = first_seq + size;
  std::uint64_t at = first_seq;
  while (at < end) {
    const std::uint64_t stop = std::min({next_eval_, next_publish_, end});
    hooks_.learn(static_cast<std::size_t>(at - first_seq), static_cast<std::size_t>(stop - at));
    at = stop;
    if (at == next_eval_) {
      if (hooks_.position() == at) evaluate(at);  // else the batch was refused: θ never stood here
      next_eval_ += eval_every_;
    }
    if (at == next_publish_) {
      publish();
      next_publish_ += publish_every_;
    }
  }
}

void LearnerCadence::finish() {
  if (!started_) return;
  const std::uint64_t at = hooks_.position();
  if (!last_evaluation_ || *last_evaluation_ != at) evaluate(at);
}

}  // namespace chorus
