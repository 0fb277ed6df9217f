#include "bench_transport.hpp"

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <memory>
#include <stdexcept>

#include "child_process.hpp"
#include "chorus/actor.hpp"
#include "chorus/cli_options.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/learner.hpp"
#include "chorus/random.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/registry.hpp"
#include "status_window.hpp"
#include "steady_rate.hpp"

namespace chorus::bench {
namespace {

using app::Clock;
using app::seconds_since;

}  // namespace

std::vector<std::string> bench_learner_argv(const ProcessBenchOptions& options, int i, int domain,
                                            const std::vector<std::string>& extra) {
  // Evaluation and publication would happen at multiples of these step counts: never within a
  // run (the learner evaluates once on its first batch and once at the end, before and after
  // the measured window).
  const std::string never = "1000000000000000";
  static const char* const kTasks[] = {"goal0", "goal1", "goal2", "goal3"};
  std::vector<std::string> argv{options.bin_dir + "/chorus-learner", "--task", kTasks[i % 4], "--domain",
                                std::to_string(domain), "--profiles", options.profiles, "--eval-every", never,
                                "--publish-every", never, "--status-period", "0.2", "--wait-timeout",
                                std::to_string(options.discovery_timeout_s), "--log-level", "warn"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

std::unique_ptr<dds::Participant> bench_participant(const std::string& profiles, int domain,
                                                    const std::string& system) {
  dds::ParticipantConfig config;
  config.domain = domain;
  config.profiles_file = profiles;
  config.name = "chorus-bench";
  config.system = system;
  return std::make_unique<dds::Participant>(config);
}

double inprocess_transitions_per_s(int learners, std::uint32_t batch, double warmup_s, double seconds) {
  const std::string text = load_env_config({});
  const std::unique_ptr<Policy> policy = make_policy("maze", text);
  BehaviorActor actor(make_environment("maze", text, stream_seed(1, 0, Stream::kEnvironment)), *policy,
                      BehaviorSchedule::parse("fixed"), stream_seed(1, 0, Stream::kActor));
  const EnvShape shape = actor.shape();
  const std::size_t tasks = shape.reward_names.size();
  const LearnerOptions options = LearnerFlags{}.resolve("maze");
  std::vector<Learner> team;
  team.reserve(static_cast<std::size_t>(learners));
  for (int i = 0; i < learners; ++i) team.emplace_back(*policy, static_cast<std::size_t>(i) % tasks, tasks, options);
  TransitionBatch b;
  actor.begin_batch(b);
  b.reserve(batch);
  return steady_steps_per_s(batch, warmup_s, seconds,
                            [&](std::uint64_t) { step_and_learn(actor, b, batch, team, shape); });
}

namespace {

/// The processes of one transport run: the learners and the actor, all asked to stop (SIGINT)
/// on any exit path, then reaped or killed after a grace period by their destructors.
struct TransportTeam {
  std::vector<std::unique_ptr<ChildProcess>> learners;
  std::unique_ptr<ChildProcess> actor;
  std::unique_ptr<ChildProcess> recorder;  ///< chorus-record, when the run has one

  ~TransportTeam() {
    if (actor) actor->signal(SIGINT);
    for (auto& child : learners) child->signal(SIGINT);
    if (recorder) recorder->signal(SIGINT);
  }
  /// Throws (with its log tail) when one of them exited.
  void require_running(const char* during) const {
    bench::require_running(*actor, during);
    for (const auto& child : learners) bench::require_running(*child, during);
    if (recorder) bench::require_running(*recorder, during);
  }
};

/// Starts `learners` learner processes and a lossless, fixed-behavior actor writing batches of
/// `batch` steps on `domain`; logs go to `dir`.
void start_team(TransportTeam& team, const ProcessBenchOptions& options, int learners, std::uint32_t batch,
                int domain, bool data_sharing, const std::string& dir, const std::vector<std::string>& recorder_args) {
  const std::string domain_text = std::to_string(domain);
  if (!recorder_args.empty()) {
    std::vector<std::string> argv{options.bin_dir + "/chorus-record", "--domain", domain_text, "--profiles",
                                  options.profiles, "--out", dir + "/rec", "--status-period", "0.2",
                                  "--log-level", "warn"};
    argv.insert(argv.end(), recorder_args.begin(), recorder_args.end());
    team.recorder = std::make_unique<ChildProcess>("recorder", argv, dir + "/recorder.log");
  }
  const std::string sharing = data_sharing ? "auto" : "off";
  for (int i = 0; i < learners; ++i) {
    const std::string name = "learner" + std::to_string(i);
    team.learners.push_back(std::make_unique<ChildProcess>(
        name, bench_learner_argv(options, i, domain, {"--data-sharing", sharing}), dir + "/" + name + ".log"));
  }
  team.actor = std::make_unique<ChildProcess>(
      "actor",
      std::vector<std::string>{options.bin_dir + "/chorus-actor", "--behavior", "fixed", "--flow", "lossless",
                               "--batch", std::to_string(batch), "--steps", "0", "--wait-learners",
                               std::to_string(learners + (team.recorder ? 1 : 0)), "--domain", domain_text, "--profiles", options.profiles,
                               "--status-period", "0.2", "--data-sharing", sharing, "--log-level", "warn"},
      dir + "/actor.log");
}

/// The status samples of one run: the actor's steps, CPU time and write time, each learner's
/// transitions, against the seconds since the run started.
class StatusSamples {
 public:
  StatusSamples(dds::Participant& participant, const ChildProcess& actor)
      : actor_(actor),
        actor_status_(participant.actor_status_reader(&notifier_)),
        learner_status_(participant.learner_status_reader(&notifier_)),
        recorder_status_(participant.recorder_status_reader(&notifier_)) {}

  /// Waits up to 20 ms for status samples and records them.
  void collect() {
    notifier_.wait_for(std::chrono::milliseconds(20));
    dds::ActorStatusMsg a;
    dds::SampleMeta meta;
    while (actor_status_->take(a, &meta)) {
      if (!meta.valid_data || a.steps == 0) continue;
      const auto cpu = actor_.cpu_ns();
      if (!cpu) continue;
      const double t = seconds_since(start_);
      if (first_step_at < 0) first_step_at = t;
      actor_points.push_back({t, a.steps, *cpu, a.blocked_seconds});
    }
    dds::LearnerStatusMsg l;
    while (learner_status_->take(l, &meta))
      if (meta.valid_data) learner_points[l.learner_id].push_back({seconds_since(start_), l.transitions_seen, 0, 0});
    while (recorder_status_->take(recorder_last, &meta))
      if (meta.valid_data) {
        recorder_points.push_back({seconds_since(start_), recorder_last.steps, 0, 0});
        recorder_max_lag = std::max(recorder_max_lag, recorder_last.lag_steps);
      }
  }
  /// Seconds since the run started.
  double elapsed() const { return seconds_since(start_); }

  double first_step_at = -1;  ///< when the actor was first seen stepping (-1: not yet)
  std::vector<Point> actor_points;
  std::map<std::uint64_t, std::vector<Point>> learner_points;
  std::vector<Point> recorder_points;     ///< the recorder's transitions on disk
  dds::RecorderStatusMsg recorder_last;   ///< its latest status
  std::uint64_t recorder_max_lag = 0;     ///< the largest lag behind the actor it reported

 private:
  const ChildProcess& actor_;
  const Clock::time_point start_ = Clock::now();
  dds::Notifier notifier_;
  std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> actor_status_;
  std::unique_ptr<dds::Reader<dds::LearnerStatusMsg>> learner_status_;
  std::unique_ptr<dds::Reader<dds::RecorderStatusMsg>> recorder_status_;
};

/// The actor ends its stream (SIGINT) and the learners finish it; whatever still runs after a
/// few seconds is stopped (the measurement is complete already).
void finish_team(TransportTeam& team) {
  team.actor->signal(SIGINT);
  for (auto& child : team.learners)
    if (!child->wait(5.0)) {
      std::printf("transport: %s had not finished the stream 5 s after the actor stopped; stopping it\n",
                  child->name().c_str());
      child->stop(5.0);
    }
  if (!team.actor->wait(10.0)) team.actor->stop(5.0);
  if (team.recorder) {
    team.recorder->signal(SIGINT);  // it finishes its file (summary, fsync)
    if (!team.recorder->wait(20.0)) team.recorder->stop(5.0);
  }
}

/// The figures of the window [from, to] of `samples` into `result`.
void measure_window(const StatusSamples& samples, double from, double to, TransportResult& result) {
  const auto aw = window(samples.actor_points, from, to);
  if (!aw.first) throw std::runtime_error("transport: fewer than two actor status samples in the window");
  result.window_s = aw.second->t - aw.first->t;
  result.actor_steps_per_s = rate(aw);
  const double steps = static_cast<double>(aw.second->value - aw.first->value);
  const double cpu = static_cast<double>(aw.second->cpu_ns - aw.first->cpu_ns);
  result.actor_cpu_ns_per_transition = steps > 0 ? cpu / steps : std::numeric_limits<double>::quiet_NaN();
  result.actor_cpu_fraction = cpu * 1e-9 / result.window_s;
  result.actor_blocked_fraction = (aw.second->blocked_s - aw.first->blocked_s) / result.window_s;
  if (static_cast<int>(samples.learner_points.size()) < result.learners)
    throw std::runtime_error("transport: status of only " + std::to_string(samples.learner_points.size()) + " of " +
                             std::to_string(result.learners) + " learners received");
  result.transitions_per_s_per_learner = samples.learner_points.empty() ? 0 : std::numeric_limits<double>::infinity();
  for (const auto& [id, points] : samples.learner_points) {
    const auto lw = window(points, from, to);
    if (!lw.first) throw std::runtime_error("transport: fewer than two status samples of a learner in the window");
    result.transitions_per_s_per_learner = std::min(result.transitions_per_s_per_learner, rate(lw));
    result.fastest_learner_transitions_per_s = std::max(result.fastest_learner_transitions_per_s, rate(lw));
  }
  if (result.recorder_args.empty()) return;
  const auto rw = window(samples.recorder_points, from, to);
  if (!rw.first) throw std::runtime_error("transport: fewer than two recorder status samples in the window");
  result.recorder_steps_per_s = rate(rw);
  const dds::RecorderStatusMsg& last = samples.recorder_last;
  result.recorder_bytes_per_step =
      last.steps > 0 ? static_cast<double>(last.bytes_written) / static_cast<double>(last.steps) : 0.0;
  result.recorder_compression_ratio = last.compression_ratio;
  result.recorder_lag_steps = samples.recorder_max_lag;
}

}  // namespace

std::uint64_t data_sharing_mapped_bytes(int pid) {
  std::ifstream maps("/proc/" + std::to_string(pid) + "/maps");
  std::uint64_t bytes = 0;
  std::string line;
  while (std::getline(maps, line)) {
    if (line.find("fast_datasharing_") == std::string::npos) continue;
    const auto dash = line.find('-');
    const auto space = line.find(' ');
    if (dash == std::string::npos || space == std::string::npos || space < dash) continue;
    bytes += std::stoull(line.substr(dash + 1, space - dash - 1), nullptr, 16) -
             std::stoull(line.substr(0, dash), nullptr, 16);
  }
  return bytes;
}

TransportResult run_transport(const ProcessBenchOptions& options, int learners, std::uint32_t batch, int domain,
                              bool data_sharing, const std::vector<std::string>& recorder_args) {
  TransportResult result;
  result.recorder_args = recorder_args;
  result.learners = learners;
  result.batch = batch;
  result.domain = domain;
  result.data_sharing = data_sharing;
  result.load_average = load_average_1min();
  std::string dir = options.work_dir + "/transport-n" + std::to_string(learners) + "-b" + std::to_string(batch) +
                    (data_sharing ? "-ds" : "");
  for (const std::string& arg : recorder_args) dir += (arg.rfind("--", 0) == 0 ? "-" + arg.substr(2) : "-" + arg);
  std::filesystem::create_directories(dir);
  // The benchmark's own participant only reads the ~5 Hz status topics.
  const auto participant = bench_participant(options.profiles, domain);
  TransportTeam team;
  start_team(team, options, learners, batch, domain, data_sharing, dir, recorder_args);
  StatusSamples samples(*participant, *team.actor);
  // Discovery and start-up, with a deadline: the actor steps once every learner is matched.
  while (samples.first_step_at < 0) {
    check_interrupted();
    team.require_running("start-up");
    if (samples.elapsed() > options.discovery_timeout_s)
      throw std::runtime_error("transport: the actor did not start stepping within " +
                               std::to_string(options.discovery_timeout_s) + " s; actor log tail:\n" +
                               team.actor->log_tail());
    samples.collect();
  }
  const double from = samples.first_step_at + options.warmup_s;
  const double to = from + options.seconds;
  while (samples.elapsed() < to + 0.5) {  // a little past the window, for its last readings
    check_interrupted();
    team.require_running("the measurement");
    samples.collect();
    if (samples.elapsed() > from && result.learner_shared_bytes == 0)
      result.learner_shared_bytes = data_sharing_mapped_bytes(team.learners.front()->pid());
  }
  finish_team(team);
  samples.collect();  // the recorder's last status, as it finished
  measure_window(samples, from, to, result);
  std::filesystem::remove_all(dir + "/rec");  // the recording itself is not kept (its figures are)
  return result;
}

}  // namespace chorus::bench
