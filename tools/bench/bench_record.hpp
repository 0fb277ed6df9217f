#pragma once
#include <functional>
#include <nlohmann/json.hpp>

#include "bench_transport.hpp"

namespace chorus::bench {

/// chorus-bench's "record" case: a lossless fixed-behavior maze actor (batch `batch`) with
/// `learners` learner processes, without and with a chorus-record (zstd and lz4 with its writer
/// thread, zstd with --inline-writes), then the same with no learner (actor and recorder alone:
/// the actor starts at once, and the window starts once the recorder reports data, so the
/// recorder is the only reader holding the actor back: its own ceiling over DDS); then
/// run_record_inprocess(). Each process run takes the domain `next_domain()` gives.
/// Prints one line per run and returns the rows as JSON ("record": [...], "record_inprocess":
/// [...]); a failed run is a row with its error, and the other runs go on.
nlohmann::json run_record_case(const ProcessBenchOptions& options, int learners, std::uint32_t batch,
                               const std::function<int()>& next_domain);

/// The recorder's file writer without DDS: serialized maze batches of `batch` steps (cycled)
/// through chorus-record's RecordingSink into options.work_dir for options.seconds each, for
/// zstd, lz4 and none, with the writer thread and inline. Rows: transitions/s, MB/s written and
/// of CDR, B/step, compression ratio, load average.
nlohmann::json run_record_inprocess(const ProcessBenchOptions& options, std::uint32_t batch);

/// The runs of run_record_case: recorder flags (empty: no recorder) and learner counts.
struct RecordRun {
  int learners = 0;
  std::vector<std::string> recorder_args;
};
/// The list run_record_case measures, in order.
std::vector<RecordRun> record_runs(int learners);

}  // namespace chorus::bench
