#include "batch_sender.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "chorus/app/support.hpp"

namespace chorus {

using app::Clock;
using app::seconds_since;

bool BatchSender::send(const TransitionBatch& batch, const WhileBlocked& while_blocked) {
  if (batch.size() == 0) return true;
  const auto batch_start = Clock::now();
  for (;;) {
    const auto write_start = Clock::now();
    const bool ok = write_(batch);
    const double took = seconds_since(write_start);
    blocked_seconds_ += took;
    max_write_seconds_ = std::max(max_write_seconds_, took);
    if (ok) break;
    ++write_failures_;
    if (!lossless_) {
      spdlog::warn("dropped batch at step {} (write refused)", batch.first_seq);
      break;
    }
    if (!while_blocked(seconds_since(batch_start))) return false;
  }
  ++batches_written_;
  stream_end_ = batch.first_seq + batch.size();  // realtime: also when dropped (the learners see the gap)
  return true;
}

}  // namespace chorus
