#include "bench_fleet.hpp"

#include <csignal>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>

#include "child_process.hpp"
#include "chorus/actor.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/fleet.hpp"
#include "chorus/random.hpp"
#include "chorus/registry.hpp"
#include "status_window.hpp"
#include "steady_rate.hpp"

namespace chorus::bench {

using app::Clock;
using app::seconds_since;

double inprocess_fleet_transitions_per_s(int actors, int learners, std::uint32_t batch, double warmup_s,
                                         double seconds) {
  const std::string text = load_env_config({});
  const std::unique_ptr<Policy> policy = make_policy("maze", text);
  std::vector<std::unique_ptr<BehaviorActor>> fleet;
  for (int a = 0; a < actors; ++a)
    fleet.push_back(std::make_unique<BehaviorActor>(
        make_environment("maze", text, stream_seed(1, static_cast<std::uint64_t>(a), Stream::kEnvironment)), *policy,
        BehaviorSchedule::parse("fixed"), stream_seed(1, static_cast<std::uint64_t>(a), Stream::kActor),
        static_cast<std::uint64_t>(a + 1), 1));
  const EnvShape shape = fleet.front()->shape();
  const std::size_t tasks = shape.reward_names.size();
  const LearnerOptions options = LearnerFlags{}.resolve("maze");
  std::vector<FleetLearner> team;
  team.reserve(static_cast<std::size_t>(learners));
  for (int i = 0; i < learners; ++i)
    team.emplace_back(*policy, static_cast<std::size_t>(i) % tasks, tasks, options, static_cast<std::size_t>(actors));
  TransitionBatch b;
  b.reserve(batch);
  return steady_steps_per_s(batch, warmup_s, seconds, [&](std::uint64_t n) {
    step_and_learn(*fleet[n % fleet.size()], b, batch, team, shape);  // a round robin of the actors' batches
  });
}

namespace {

/// The processes of one fleet run, asked to stop (SIGINT) on any exit path, then reaped or
/// killed after a grace period by their destructors.
struct FleetTeam {
  std::vector<std::unique_ptr<ChildProcess>> actors;
  std::vector<std::unique_ptr<ChildProcess>> learners;

  ~FleetTeam() {
    for (auto& child : actors) child->signal(SIGINT);
    for (auto& child : learners) child->signal(SIGINT);
  }
  void require_running(const char* during) const {
    for (const auto& child : actors) bench::require_running(*child, during);
    for (const auto& child : learners) bench::require_running(*child, during);
  }
};

/// One fleet run's processes on `domain`, system `system`; logs to `dir`.
void start_fleet(FleetTeam& team, const ProcessBenchOptions& options, int actors, int learners, std::uint32_t batch,
                 int domain, const std::string& system, const std::string& dir) {
  const std::string domain_text = std::to_string(domain);
  for (int i = 0; i < learners; ++i) {
    const std::string name = "learner" + std::to_string(i);
    team.learners.push_back(std::make_unique<ChildProcess>(
        name, bench_learner_argv(options, i, domain, {"--system", system}), dir + "/" + name + ".log"));
  }
  for (int a = 1; a <= actors; ++a) {
    const std::string name = "actor" + std::to_string(a);
    team.actors.push_back(std::make_unique<ChildProcess>(
        name,
        std::vector<std::string>{options.bin_dir + "/chorus-actor", "--actor-id", std::to_string(a), "--seed",
                                 std::to_string(a), "--behavior", "fixed", "--flow", "lossless", "--batch",
                                 std::to_string(batch), "--steps", "0", "--wait-learners", std::to_string(learners),
                                 "--domain", domain_text, "--system", system, "--profiles", options.profiles,
                                 "--status-period", "0.2", "--log-level", "warn"},
        dir + "/" + name + ".log"));
  }
}

/// The learners' and actors' status samples of one run, against the seconds since it started.
struct FleetSamples {
  explicit FleetSamples(dds::Participant& participant)
      : actor_status(participant.actor_status_reader(&notifier)),
        learner_status(participant.learner_status_reader(&notifier)) {}

  void collect() {
    notifier.wait_for(std::chrono::milliseconds(20));
    dds::SampleMeta meta;
    dds::ActorStatusMsg a;
    while (actor_status->take(a, &meta))
      if (meta.valid_data && a.steps > 0) {
        if (first_step_at < 0) first_step_at = seconds_since(start);
        actor_points[a.actor_id].push_back({seconds_since(start), a.steps, 0, 0});
      }
    dds::LearnerStatusMsg l;
    while (learner_status->take(l, &meta))
      if (meta.valid_data) learner_points[l.learner_id].push_back({seconds_since(start), l.transitions_seen, 0, 0});
  }

  const Clock::time_point start = Clock::now();
  dds::Notifier notifier;
  std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> actor_status;
  std::unique_ptr<dds::Reader<dds::LearnerStatusMsg>> learner_status;
  double first_step_at = -1;
  std::map<std::uint64_t, std::vector<Point>> actor_points, learner_points;
};

/// The slowest and the summed rate of `series` over [from, to]; throws when one has fewer than
/// two samples in it or fewer than `expected` series arrived.
std::pair<double, double> slowest_and_sum(const std::map<std::uint64_t, std::vector<Point>>& series,
                                          std::size_t expected, double from, double to, const char* what) {
  if (series.size() < expected)
    throw std::runtime_error(std::string("fleet: status of ") + std::to_string(series.size()) + " of " +
                             std::to_string(expected) + " " + what);
  double slowest = std::numeric_limits<double>::infinity(), sum = 0;
  for (const auto& [id, points] : series) {
    const auto w = window(points, from, to);
    if (!w.first) throw std::runtime_error(std::string("fleet: fewer than two status samples of one of the ") + what);
    slowest = std::min(slowest, rate(w));
    sum += rate(w);
  }
  return {slowest, sum};
}

nlohmann::json run_fleet(const ProcessBenchOptions& options, int actors, int learners, std::uint32_t batch,
                         int domain) {
  const std::string dir = options.work_dir + "/fleet-k" + std::to_string(actors);
  std::filesystem::create_directories(dir);
  const std::string system = "bench" + std::to_string(actors);
  const auto participant = bench_participant(options.profiles, domain, system);  // the system's status topics
  FleetTeam team;
  start_fleet(team, options, actors, learners, batch, domain, system, dir);
  FleetSamples samples(*participant);
  while (samples.first_step_at < 0 || samples.actor_points.size() < static_cast<std::size_t>(actors)) {
    check_interrupted();
    team.require_running("start-up");
    if (seconds_since(samples.start) > options.discovery_timeout_s)
      throw std::runtime_error("fleet: not every actor was stepping within " +
                               std::to_string(options.discovery_timeout_s) + " s; actor1 log tail:\n" +
                               team.actors.front()->log_tail());
    samples.collect();
  }
  const double from = seconds_since(samples.start) + options.warmup_s;
  const double to = from + options.seconds;
  while (seconds_since(samples.start) < to + 0.5) {
    check_interrupted();
    team.require_running("the measurement");
    samples.collect();
  }
  const auto learner_rates =
      slowest_and_sum(samples.learner_points, static_cast<std::size_t>(learners), from, to, "learners");
  const auto actor_rates = slowest_and_sum(samples.actor_points, static_cast<std::size_t>(actors), from, to, "actors");
  return {{"actors", actors}, {"learners", learners}, {"batch", batch}, {"domain", domain},
          {"transitions_per_s_per_learner", learner_rates.first}, {"actor_steps_per_s_total", actor_rates.second},
          {"slowest_actor_steps_per_s", actor_rates.first}};
}

}  // namespace

nlohmann::json run_fleet_case(const ProcessBenchOptions& options, const std::vector<long>& actor_counts, int learners,
                              std::uint32_t batch, const std::function<int()>& take_domain) {
  nlohmann::json rows = nlohmann::json::array();
  for (const long k : actor_counts) {
    const int actors = static_cast<int>(k);
    nlohmann::json row;
    const double load = load_average_1min();
    try {
      row = run_fleet(options, actors, learners, batch, take_domain());
      const double inproc = inprocess_fleet_transitions_per_s(actors, learners, batch, options.warmup_s,
                                                              options.seconds);
      row["inproc_transitions_per_s"] = inproc;
      row["ratio"] = row["transitions_per_s_per_learner"].get<double>() / inproc;
      std::printf("fleet: K=%d actors x N=%d learners: %.0f transitions/s per learner (in process %.0f, ratio "
                  "%.2f), actors %.0f steps/s in all\n",
                  actors, learners, row["transitions_per_s_per_learner"].get<double>(), inproc,
                  row["ratio"].get<double>(), row["actor_steps_per_s_total"].get<double>());
    } catch (const std::runtime_error& e) {
      if (dynamic_cast<const Interrupted*>(&e)) throw;
      row = {{"actors", actors}, {"learners", learners}, {"error", e.what()}};
      std::printf("fleet: K=%d failed: %s\n", actors, e.what());
    }
    row["load_average"] = load;
    rows.push_back(row);
  }
  return {{"fleet", rows}};
}

}  // namespace chorus::bench
