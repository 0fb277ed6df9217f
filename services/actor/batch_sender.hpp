#pragma once
#include <cstdint>
#include <functional>

#include "chorus/transition.hpp"

namespace chorus {

/// The actor's side of the transition stream's back-pressure: writes each batch, and in
/// lossless flow retries a refused write (a full history: a learner is behind) until it goes
/// through or the wait is given up; in realtime flow a refused batch is dropped (the learners
/// see a gap). Fed the write itself, so it knows nothing of DDS.
class BatchSender {
 public:
  /// Writes a batch; false when refused (nothing was sent).
  using Write = std::function<bool(const TransitionBatch&)>;
  /// Called between refused lossless writes with the seconds waited so far; false gives up.
  using WhileBlocked = std::function<bool(double waited_seconds)>;

  /// Sends with `write`; `lossless` retries refused writes, otherwise they are dropped.
  BatchSender(Write write, bool lossless) : write_(std::move(write)), lossless_(lossless) {}

  /// Sends `batch` (nothing when empty). True when it entered the stream (realtime: also when
  /// dropped, since the stream moved past it); false when `while_blocked` gave up.
  bool send(const TransitionBatch& batch, const WhileBlocked& while_blocked);

  /// Steps in the published stream: what EndOfStream announces.
  std::uint64_t stream_end() const { return stream_end_; }
  /// Batches written.
  std::uint64_t batches_written() const { return batches_written_; }
  /// Writes refused.
  std::uint64_t write_failures() const { return write_failures_; }
  /// Seconds spent in writes.
  double blocked_seconds() const { return blocked_seconds_; }
  /// The longest single write, seconds.
  double max_write_seconds() const { return max_write_seconds_; }

 private:
  Write write_;
  bool lossless_;
  std::uint64_t stream_end_ = 0;
  std::uint64_t batches_written_ = 0;
  std::uint64_t write_failures_ = 0;
  double blocked_seconds_ = 0.0;
  double max_write_seconds_ = 0.0;
};

}  // namespace chorus
