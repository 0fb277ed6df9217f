#pragma once
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <vector>

#include "bench_transport.hpp"

namespace chorus::bench {

/// Transitions per second each of 4 FleetLearners (tasks goal0..goal3) consumes in one process
/// fed by `actors` maze BehaviorActors (fixed behavior, each its own seed and actor id) in a
/// round robin of batches of `batch` steps: the in-process equivalent of a fleet. Measured over
/// `seconds` after `warmup_s`.
double inprocess_fleet_transitions_per_s(int actors, int learners, std::uint32_t batch, double warmup_s,
                                         double seconds);

/// chorus-bench's "fleet" case: for each K of `actor_counts`, K chorus-actor processes (fixed
/// behavior, lossless, batches of `batch`, ids 1..K) and `learners` chorus-learner processes,
/// all of one named system, so that every learner learns every actor's stream (docs/fleet.md);
/// the slowest learner's transitions/s over the steady-state window, the actors' steps/s in
/// all, and the ratio to the in-process equivalent. Each run on the domain `take_domain` gives.
/// Prints one line per K; returns {"fleet": [rows]} (a failed run: a row with "error").
nlohmann::json run_fleet_case(const ProcessBenchOptions& options, const std::vector<long>& actor_counts, int learners,
                              std::uint32_t batch, const std::function<int()>& take_domain);

}  // namespace chorus::bench
