#pragma once
#include <functional>
#include <nlohmann/json.hpp>

#include "bench_transport.hpp"

namespace chorus::bench {

/// chorus-bench's "record" case: a lossless fixed-behavior maze actor (batch `batch`) with
/// `learners` learner processes, without and with a chorus-record (zstd and lz4, each with
/// its writer thread and with --inline-writes), and the same beside one learner only (the
/// recorder's own sustained rate to disk when it is the slowest reader; the actor needs a
/// learner's parameters to start, so the recorder cannot be its only reader). Each run takes the domain `next_domain()` gives.
/// Prints one line per run and returns the rows as JSON ("record": [...]); a failed run is a
/// row with its error, and the other runs go on.
nlohmann::json run_record_case(const ProcessBenchOptions& options, int learners, std::uint32_t batch,
                               const std::function<int()>& next_domain);

/// The runs of run_record_case: recorder flags (empty: no recorder) and learner counts.
struct RecordRun {
  int learners = 0;
  std::vector<std::string> recorder_args;
};
/// The list run_record_case measures, in order.
std::vector<RecordRun> record_runs(int learners);

}  // namespace chorus::bench
