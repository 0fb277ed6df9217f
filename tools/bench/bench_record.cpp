#include "bench_record.hpp"

#include <cstdio>

#include "child_process.hpp"
#include "chorus/app/support.hpp"
#include "load_average.hpp"

namespace chorus::bench {

std::vector<RecordRun> record_runs(int learners) {
  std::vector<RecordRun> runs{{learners, {}}};
  for (const int n : {learners, 1})
    for (const char* compression : {"zstd", "lz4"}) {
      runs.push_back({n, {"--compression", compression}});
      runs.push_back({n, {"--compression", compression, "--inline-writes"}});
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

}  // namespace

nlohmann::json run_record_case(const ProcessBenchOptions& options, int learners, std::uint32_t batch,
                               const std::function<int()>& next_domain) {
  std::printf("record: maze, --behavior fixed --flow lossless --batch %u, %d learners (and 1: the "
              "recorder nearly alone; the actor starts once a learner has published parameters), "
              "%.1f s warm-up + %.1f s window\n",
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
    if (run.recorder_args.empty() && r.error.empty()) base = r.actor_steps_per_s;
    if (r.error.empty())
      std::printf("record N=%d %s: actor %.0f steps/s (%.2f of no recorder), recorder %.0f transitions/s to disk, "
                  "%.2f B/step, compression %.1fx, largest lag %llu steps\n",
                  run.learners, what.c_str(), r.actor_steps_per_s, base > 0 ? r.actor_steps_per_s / base : 0.0,
                  r.recorder_steps_per_s, r.recorder_bytes_per_step, r.recorder_compression_ratio,
                  static_cast<unsigned long long>(r.recorder_lag_steps));
    std::fflush(stdout);
    rows.push_back(record_json(r, base));
  }
  return {{"record", rows}};
}

}  // namespace chorus::bench
