#include "bench_record.hpp"

#include <chrono>
#include <cstdio>
#include <filesystem>

#include "bench_learner.hpp"
#include "bench_replay.hpp"
#include "child_process.hpp"
#include "chorus/app/support.hpp"
#include "chorus/dds/wire_codec.hpp"
#include "load_average.hpp"
#include "recorded_topics.hpp"

namespace chorus::bench {

std::vector<RecordRun> record_runs(int learners) {
  std::vector<RecordRun> runs;
  for (const int n : {learners, 0}) {
    runs.push_back({n, {}});
    for (const char* compression : {"zstd", "lz4"}) runs.push_back({n, {"--compression", compression}});
    runs.push_back({n, {"--compression", "zstd", "--inline-writes"}});
  }
  return runs;
}

namespace {

nlohmann::json record_json(const TransportResult& r, double base_actor_rate) {
  nlohmann::json row = {{"learners", r.learners},  {"batch", r.batch}, {"recorder", app::join(r.recorder_args, " ")},
                        {"domain", r.domain},      {"load_average", r.load_average}};
  if (!r.error.empty()) {
    row["error"] = r.error;
    return row;
  }
  row["actor_steps_per_s"] = r.actor_steps_per_s;
  row["actor_ratio_to_no_recorder"] = base_actor_rate > 0 ? r.actor_steps_per_s / base_actor_rate : 0.0;
  row["slowest_learner_transitions_per_s"] = r.transitions_per_s_per_learner;
  row["recorder_transitions_per_s"] = r.recorder_steps_per_s;
  row["recorder_bytes_per_step"] = r.recorder_bytes_per_step;
  row["recorder_compression_ratio"] = r.recorder_compression_ratio;
  row["recorder_max_lag_steps"] = r.recorder_lag_steps;
  row["actor_blocked_fraction"] = r.actor_blocked_fraction;
  return row;
}

std::uint64_t now_ns() {
  return static_cast<std::uint64_t>(std::chrono::duration_cast<std::chrono::nanoseconds>(
                                        std::chrono::system_clock::now().time_since_epoch())
                                        .count());
}

/// The serialized TransitionBatch samples of a fixed-behavior maze stream (batches of `batch`).
std::vector<dds::CdrBytes> serialized_maze_batches(std::size_t steps, std::uint32_t batch) {
  const std::string text = load_env_config({});
  const auto policy = make_policy("maze", text);
  std::vector<dds::CdrBytes> samples;
  for (const TransitionBatch& b : cut_batches(record_stream("maze", text, *policy, steps, 1), batch))
    samples.push_back(dds::encode(b));
  return samples;
}

/// One in-process row: `samples` (cycled) through chorus-record's RecordingSink for `seconds`,
/// then the file closed (summary, fsync); the rates count the close.
nlohmann::json sink_row(const std::vector<dds::CdrBytes>& samples, std::uint32_t batch, const std::string& compression,
                        bool background, double seconds, const std::string& dir) {
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  record::SinkOptions options;  // chorus-record's defaults but for the two varied here
  options.dir = dir;
  options.writer.compression = mcap::parse_compression(compression);
  options.writer.chunk_size = std::size_t{4096} * 1024;
  options.writer.background = background;
  const double load = load_average_1min();
  const auto start = std::chrono::steady_clock::now();
  record::RecordingSink sink(options, record::recorded_topics());
  std::uint64_t steps = 0;
  for (std::size_t i = 0; std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds;
       i = (i + 1) % samples.size()) {
    const std::uint64_t t = now_ns();
    sink.write(1, t, t, samples[i]);
    steps += batch;
  }
  sink.close();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const double rate = static_cast<double>(steps) / elapsed;
  const double disk_mb_s = static_cast<double>(sink.bytes()) / elapsed / 1e6;
  const double cdr_mb_s = static_cast<double>(sink.uncompressed_bytes()) / elapsed / 1e6;
  std::printf("record in process (%s, %s): %.0f transitions/s to disk, %.1f MB/s written (%.1f MB/s of CDR), "
              "%.2f B/step, compression %.1fx, load %.2f\n",
              compression.c_str(), background ? "writer thread" : "inline", rate, disk_mb_s, cdr_mb_s,
              static_cast<double>(sink.bytes()) / static_cast<double>(steps), sink.compression_ratio(), load);
  std::fflush(stdout);
  std::filesystem::remove_all(dir);
  return {{"compression", compression},          {"writer_thread", background},
          {"transitions_per_s", rate},           {"disk_mb_per_s", disk_mb_s},
          {"cdr_mb_per_s", cdr_mb_s},            {"bytes_per_step", static_cast<double>(sink.bytes()) / steps},
          {"compression_ratio", sink.compression_ratio()}, {"seconds", elapsed},
          {"load_average", load}};
}

}  // namespace

nlohmann::json run_record_inprocess(const ProcessBenchOptions& options, std::uint32_t batch) {
  const std::vector<dds::CdrBytes> samples = serialized_maze_batches(std::size_t{256} * 1024, batch);
  std::printf("record in process: %zu serialized maze batches of %u steps (cycled) through chorus-record's file "
              "writer (RecordingSink, 4 MB chunks) into %s, %.1f s each\n",
              samples.size(), batch, options.work_dir.c_str(), options.seconds);
  nlohmann::json rows = nlohmann::json::array();
  for (const char* compression : {"zstd", "lz4", "none"})
    for (const bool background : {true, false})
      rows.push_back(sink_row(samples, batch, compression, background, options.seconds, options.work_dir + "/sink"));
  return rows;
}

nlohmann::json run_record_case(const ProcessBenchOptions& options, int learners, std::uint32_t batch,
                               const std::function<int()>& next_domain) {
  std::printf("record: maze, --behavior fixed --flow lossless --batch %u, %d learners, then none (actor and "
              "recorder alone: the window starts once the recorder records), %.1f s warm-up + %.1f s window\n",
              batch, learners, options.warmup_s, options.seconds);
  nlohmann::json rows = nlohmann::json::array();
  double base = 0;  // the actor's rate with the learners and no recorder
  for (const RecordRun& run : record_runs(learners)) {
    TransportResult r;
    const int domain = next_domain();
    const std::string what = run.recorder_args.empty() ? "no recorder" : app::join(run.recorder_args, " ");
    std::printf("record N=%d %s: running (domain %d, load %.2f)...\n", run.learners, what.c_str(), domain,
                load_average_1min());
    std::fflush(stdout);
    try {
      r = run_transport(options, run.learners, batch, domain, false, run.recorder_args);
    } catch (const std::runtime_error& e) {  // a failed row; the other runs go on
      if (dynamic_cast<const Interrupted*>(&e)) throw;
      r.learners = run.learners;
      r.batch = batch;
      r.domain = domain;
      r.recorder_args = run.recorder_args;
      r.load_average = load_average_1min();
      r.error = e.what();
      std::printf("record N=%d %s: FAILED: %s\n", run.learners, what.c_str(), r.error.c_str());
    }
    if (run.recorder_args.empty()) base = r.error.empty() ? r.actor_steps_per_s : 0.0;
    if (r.error.empty())
      std::printf("record N=%d %s: actor %.0f steps/s (%.2f of no recorder), recorder %.0f transitions/s to disk, "
                  "%.2f B/step, compression %.1fx, largest lag %llu steps\n",
                  run.learners, what.c_str(), r.actor_steps_per_s, base > 0 ? r.actor_steps_per_s / base : 0.0,
                  r.recorder_steps_per_s, r.recorder_bytes_per_step, r.recorder_compression_ratio,
                  static_cast<unsigned long long>(r.recorder_lag_steps));
    std::fflush(stdout);
    rows.push_back(record_json(r, base));
  }
  return {{"record", rows}, {"record_inprocess", run_record_inprocess(options, batch)}};
}

}  // namespace chorus::bench
