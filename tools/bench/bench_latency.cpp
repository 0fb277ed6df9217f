#include "bench_latency.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/registry.hpp"

namespace chorus::bench {
namespace {

using Clock = std::chrono::steady_clock;

std::int64_t wall_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}

/// The q-quantile (nearest rank) of `values` (sorted in place).
double quantile(std::vector<double>& values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const auto rank = static_cast<std::size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::min(values.size() - 1, rank == 0 ? 0 : rank - 1)];
}

}  // namespace

namespace {

/// Publishes versions of one task's θ (all zeros) and remembers when each went out.
struct VersionPublisher {
  std::unique_ptr<dds::Writer<dds::PolicyParamsMsg>> writer;
  dds::PolicyParamsMsg params;
  std::map<std::uint32_t, std::int64_t> published_at;  ///< version -> wall clock ns

  VersionPublisher(dds::Participant& participant, const std::string& task, std::size_t num_params)
      : writer(participant.params_writer(task)) {
    params.task = task;
    params.learner_id = 0xbe7c4;
    params.publish_every = 1;
    params.theta.assign(num_params, 0.0);
  }
  void publish(std::uint32_t version) {
    params.version = version;
    published_at[version] = wall_ns();
    if (!writer->write(params)) throw std::runtime_error("latency: cannot publish parameters");
  }
};

/// What the transitions tell: when the actor first used each version, and how long one
/// transition took to arrive.
struct LatencySamples {
  std::vector<double> latencies_ms, delivery_ms, upper_bound_ms;
  std::uint32_t newest_seen = 0;
  bool stepping = false;

  /// Takes every waiting batch of `batches`.
  void drain(dds::Reader<TransitionBatch>& batches, const VersionPublisher& versions) {
    TransitionBatch batch;
    dds::SampleMeta meta;
    while (batches.take(batch, &meta)) {
      if (!meta.valid_data) continue;
      const std::int64_t received = wall_ns();
      stepping = true;
      delivery_ms.push_back(static_cast<double>(received - meta.source_time_ns) * 1e-6);
      for (std::size_t i = 0; i < batch.size(); ++i) {
        const std::uint32_t v = batch.param_version[i];
        if (batch.behavior_policy[i] != 0 || v <= newest_seen) continue;
        newest_seen = v;
        const auto it = versions.published_at.find(v);
        if (it == versions.published_at.end() || v == 1) continue;
        latencies_ms.push_back(static_cast<double>(meta.source_time_ns - it->second) * 1e-6);
        upper_bound_ms.push_back(static_cast<double>(received - it->second) * 1e-6);
      }
    }
  }
};

void require_actor_running(ChildProcess& actor) {
  if (const auto code = actor.poll())
    throw std::runtime_error("latency: the actor exited with code " + std::to_string(*code) + "; log tail:\n" +
                             actor.log_tail());
}

/// The quantiles of `samples` (sorted in place) into `result` (`published` versions after the first).
void summarize(LatencySamples& samples, std::size_t published, LatencyResult& result) {
  result.count = samples.latencies_ms.size();
  result.missed = published - result.count;
  if (samples.latencies_ms.empty()) throw std::runtime_error("latency: the actor never used a published version");
  result.max_ms = *std::max_element(samples.latencies_ms.begin(), samples.latencies_ms.end());
  result.median_ms = quantile(samples.latencies_ms, 0.5);
  result.p99_ms = quantile(samples.latencies_ms, 0.99);
  result.received_median_ms = quantile(samples.upper_bound_ms, 0.5);
  result.received_p99_ms = quantile(samples.upper_bound_ms, 0.99);
  result.delivery_median_ms = quantile(samples.delivery_ms, 0.5);
  result.delivery_p99_ms = quantile(samples.delivery_ms, 0.99);
}

}  // namespace

LatencyResult run_latency(const ProcessBenchOptions& options, const LatencyOptions& latency,
                          const std::string& transport, int domain) {
  LatencyResult result;
  result.transport = transport;
  result.profiles = options.profiles;
  result.domain = domain;
  result.load_average = load_average_1min();
  const std::string dir = options.work_dir + "/latency-" + transport;
  std::filesystem::create_directories(dir);
  const std::string task = "goal0";
  const auto participant = bench_participant(options.profiles, domain);
  dds::Notifier notifier;
  VersionPublisher versions(*participant, task, make_policy("maze", load_env_config({}))->num_params());
  auto batches = participant->transition_reader(dds::FlowMode::kRealtime, &notifier);
  auto specs = participant->env_spec_reader(&notifier);
  ChildProcess actor("actor",
                     {options.bin_dir + "/chorus-actor", "--behavior", "task:" + task, "--flow", "realtime", "--batch",
                      "1", "--rate", std::to_string(latency.rate), "--steps", "0", "--wait-learners", "1", "--domain",
                      std::to_string(domain), "--profiles", options.profiles, "--log-level", "warn"},
                     dir + "/actor.log");
  LatencySamples samples;
  const auto start = Clock::now();
  bool bound = false;  // the actor acts on parameters bound to its id and epoch (its EnvSpec)
  while (!samples.stepping) {
    check_interrupted();
    require_actor_running(actor);
    if (std::chrono::duration<double>(Clock::now() - start).count() > options.discovery_timeout_s)
      throw std::runtime_error("latency: no transition within " + std::to_string(options.discovery_timeout_s) +
                               " s; actor log tail:\n" + actor.log_tail());
    notifier.wait_for(std::chrono::milliseconds(20));
    dds::EnvSpecMsg spec;
    dds::SampleMeta meta;
    while (!bound && specs->take(spec, &meta))
      if (meta.valid_data) {
        versions.params.actor_id = spec.actor_id;
        versions.params.epoch = spec.epoch;
        versions.publish(1);  // the actor starts once this task has parameters and a reader is matched
        bound = true;
      }
    samples.drain(*batches, versions);
  }
  // Let the actor settle on version 1 before the measured versions.
  const auto interval = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(latency.interval_ms));
  auto next = Clock::now() + std::chrono::milliseconds(200);
  for (std::uint32_t v = 2; v < latency.samples + 2; ++v) {
    while (Clock::now() < next) {
      check_interrupted();
      notifier.wait_for(std::chrono::milliseconds(1));
      samples.drain(*batches, versions);
    }
    require_actor_running(actor);
    versions.publish(v);
    next += interval;
  }
  const auto tail_end = Clock::now() + std::chrono::milliseconds(200);
  while (Clock::now() < tail_end) {
    notifier.wait_for(std::chrono::milliseconds(1));
    samples.drain(*batches, versions);
  }
  actor.stop(5.0);
  summarize(samples, latency.samples, result);
  return result;
}

nlohmann::json to_json(const LatencyResult& r) {
  return {{"median", r.median_ms},
          {"p99", r.p99_ms},
          {"max", r.max_ms},
          {"count", r.count},
          {"missed", r.missed},
          {"received_median", r.received_median_ms},
          {"received_p99", r.received_p99_ms},
          {"delivery_median", r.delivery_median_ms},
          {"delivery_p99", r.delivery_p99_ms},
          {"transport", r.transport},
          {"profiles", r.profiles},
          {"domain", r.domain},
          {"load_average", r.load_average}};
}

LatencyResult latency_from_json(const nlohmann::json& j) {
  LatencyResult r;
  r.median_ms = j.at("median").get<double>();
  r.p99_ms = j.at("p99").get<double>();
  r.max_ms = j.at("max").get<double>();
  r.count = j.at("count").get<std::size_t>();
  r.received_median_ms = j.at("received_median").get<double>();
  r.received_p99_ms = j.at("received_p99").get<double>();
  r.delivery_median_ms = j.at("delivery_median").get<double>();
  r.delivery_p99_ms = j.at("delivery_p99").get<double>();
  r.missed = j.at("missed").get<std::size_t>();
  r.transport = j.at("transport").get<std::string>();
  r.profiles = j.at("profiles").get<std::string>();
  r.domain = j.at("domain").get<int>();
  r.load_average = j.at("load_average").get<double>();
  return r;
}

LatencyResult run_latency_in_child(const std::string& bench_exe, const ProcessBenchOptions& options,
                                   const LatencyOptions& latency, const std::string& transport, int domain) {
  const std::string dir = options.work_dir + "/latency-" + transport;
  std::filesystem::create_directories(dir);
  const std::string json_path = dir + "/probe.json";
  std::filesystem::remove(json_path);
  ChildProcess probe("latency probe " + transport,
                     {bench_exe, "--latency-probe", transport, "--profiles", options.profiles, "--domain-base",
                      std::to_string(domain), "--bin", options.bin_dir, "--work", options.work_dir,
                      "--discovery-timeout", std::to_string(options.discovery_timeout_s), "--latency-samples",
                      std::to_string(latency.samples), "--latency-interval-ms", std::to_string(latency.interval_ms),
                      "--latency-rate", std::to_string(latency.rate), "--json", json_path},
                     dir + "/probe.log");
  const double budget = options.discovery_timeout_s + 30.0 + static_cast<double>(latency.samples) * latency.interval_ms * 1e-3;
  const auto start = Clock::now();
  std::optional<int> code;
  while (!(code = probe.wait(0.2))) {  // woken by its exit
    check_interrupted();  // ~ChildProcess stops the probe, which stops its actor
    if (std::chrono::duration<double>(Clock::now() - start).count() > budget)
      throw std::runtime_error("latency " + transport + ": the probe did not finish within " + std::to_string(budget) +
                               " s; log tail:\n" + probe.log_tail());
  }
  if (*code != 0)
    throw std::runtime_error("latency " + transport + ": the probe exited with code " + std::to_string(*code) +
                             "; log tail:\n" + probe.log_tail());
  std::ifstream file(json_path);
  return latency_from_json(nlohmann::json::parse(file));
}

}  // namespace chorus::bench
