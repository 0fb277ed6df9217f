#pragma once
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "bench_transport.hpp"

namespace chorus::bench {

/// How the parameter latency is probed.
struct LatencyOptions {
  std::size_t samples = 300;  ///< parameter versions published (one latency each)
  double interval_ms = 10.0;  ///< time between two publications
  double rate = 20000.0;      ///< actor steps per second (paced, batch 1: its polling granularity)
};

/// Parameter latency on one transport, in milliseconds.
struct LatencyResult {
  std::string transport;  ///< "shm" or "udp"
  std::string profiles;   ///< profiles file used
  int domain = 0;
  std::size_t count = 0;     ///< versions seen in use
  std::size_t missed = 0;    ///< versions replaced before the actor used them (or never seen)
  double median_ms = 0;      ///< publication -> the actor's write of the first step using it
  double p99_ms = 0;
  double max_ms = 0;
  double received_median_ms = 0;  ///< publication -> receipt of that step by the benchmark (upper bound)
  double received_p99_ms = 0;
  double delivery_median_ms = 0;  ///< one transition sample: the actor's write -> receipt
  double delivery_p99_ms = 0;
  double load_average = 0;   ///< 1-minute load average at the start
};

/// The benchmark plays the learner of task goal0: it publishes PolicyParams (version 1, 2, …,
/// every interval) while chorus-actor runs `--behavior task:goal0 --flow realtime --batch 1
/// --rate R`, and reads the TransitionBatch stream for the first step whose param_version is v.
/// Latency of v = source timestamp of that step's sample (the actor writes it right after the
/// step; same host, same clock) minus the publication of v: "published -> first used", with
/// the actor's polling granularity (once per batch: 1/R) in it. Beside it: publication ->
/// receipt of that step by the benchmark (an upper bound needing no writer clock), and the
/// one-way delivery of a transition sample. Throws std::runtime_error when the actor fails
/// or a deadline passes.
LatencyResult run_latency(const ProcessBenchOptions& options, const LatencyOptions& latency, const std::string& transport,
                          int domain);

/// run_latency() in a child process `bench_exe --latency-probe TRANSPORT ...` (Fast DDS keeps
/// the first XML profiles loaded in a process, and both profile files use the same names, so
/// each transport gets a process of its own); returns the child's result.
LatencyResult run_latency_in_child(const std::string& bench_exe, const ProcessBenchOptions& options,
                                   const LatencyOptions& latency, const std::string& transport, int domain);

/// The result as the JSON object of keys latency_shm_ms / latency_udp_ms.
nlohmann::json to_json(const LatencyResult& result);
/// Inverse of to_json().
LatencyResult latency_from_json(const nlohmann::json& j);

}  // namespace chorus::bench
