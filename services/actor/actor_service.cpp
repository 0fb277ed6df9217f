#include "actor_service.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "chorus/actor.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/random.hpp"
#include "service_support.hpp"

namespace chorus {
namespace {

using service::Clock;
using service::seconds_since;

std::string policy_name(std::int32_t policy, const EnvShape& shape) {
  return policy == kInitialPolicy ? "initial" : shape.reward_names[static_cast<std::size_t>(policy)];
}

/// One task's behavior parameters as the actor holds them.
struct TaskParams {
  std::vector<double> theta;  ///< storage BehaviorActor points at (never reallocated)
  bool known = false;
  std::uint64_t learner_id = 0;
  std::uint64_t publisher = 0;  ///< writer handle hash of the accepted samples
  std::uint32_t version = 0;
  std::uint64_t fresh_at = 0;       ///< actor step θ is current for: its stream_seq, or the join step
  std::uint64_t publish_every = 0;  ///< the learner's publication period (steps)
};

/// Why a PolicyParams sample is refused (empty when accepted).
std::string check_params(const dds::PolicyParamsMsg& msg, std::size_t num_params, const TaskParams& current) {
  if (msg.theta.size() != num_params)
    return "theta has " + std::to_string(msg.theta.size()) + " values, expected " + std::to_string(num_params);
  for (double v : msg.theta)
    if (!std::isfinite(v)) return "theta has a non-finite value";
  if (current.known && msg.learner_id == current.learner_id && msg.version <= current.version)
    return "stale version " + std::to_string(msg.version) + " (have " + std::to_string(current.version) + ")";
  return {};
}

/// The newest valid PolicyParams of each task, handed to the BehaviorActor as its behavior
/// parameters; refuses malformed or stale samples, drops a task whose learner is gone, and
/// records these schedule events.
class BehaviorParams {
 public:
  /// Tracks the tasks of `shape` (θ of `num_params` values) for `actor`, reading `reader`.
  BehaviorParams(const EnvShape& shape, std::size_t num_params, BehaviorActor& actor,
                 dds::Reader<dds::PolicyParamsMsg>& reader)
      : shape_(shape), num_params_(num_params), actor_(actor), reader_(reader), tasks_(shape.reward_names.size()) {
    for (TaskParams& p : tasks_) p.theta.assign(num_params, 0.0);
  }

  /// Takes every waiting sample (accepting or refusing each) and drops departed learners' tasks.
  void poll() {
    dds::PolicyParamsMsg msg;
    dds::SampleMeta meta;
    while (reader_.take(msg, &meta))
      if (meta.valid_data) receive(msg, meta);  // instance state changes: departures come by unmatching
    for (std::uint64_t lost : reader_.take_lost_publishers())
      for (std::size_t k = 0; k < tasks_.size(); ++k)
        if (tasks_[k].known && tasks_[k].publisher == lost) forget(k);
  }

  /// Number of tasks with parameters (in the schedule).
  std::size_t known_count() const {
    std::size_t n = 0;
    for (const TaskParams& p : tasks_) n += p.known;
    return n;
  }
  /// Names of the tasks in the schedule.
  std::vector<std::string> known_tasks() const {
    std::vector<std::string> names;
    for (std::size_t k = 0; k < tasks_.size(); ++k)
      if (tasks_[k].known) names.push_back(shape_.reward_names[k]);
    return names;
  }
  /// True when some scheduled task's θ is more than `max_lag` steps older than `step`. A
  /// learner cannot be fresher than its publication period: its bound is raised to
  /// publish_every + `batch` (otherwise the actor would wait for a θ that needs steps it has
  /// not written yet).
  bool stale(std::uint64_t step, std::uint64_t max_lag, std::uint64_t batch) const {
    for (const TaskParams& p : tasks_)
      if (p.known && p.fresh_at + std::max(max_lag, p.publish_every + batch) < step) return true;
    return false;
  }
  /// Samples accepted so far.
  std::uint64_t accepted() const { return accepted_; }
  /// Samples refused so far.
  std::uint64_t rejected() const { return rejected_; }
  /// Joins and departures: [{event, task, step}].
  const nlohmann::json& events() const { return events_; }

 private:
  void receive(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta) {
    const int task = shape_.task_index(msg.task);
    if (task < 0) {
      refuse(msg, "unknown task", 0);
      return;
    }
    // Only the partition tells who may write a task (DDS-Security grants partitions, not keys).
    if (meta.partition_task && *meta.partition_task != msg.task) {
      refuse(msg, "written in the partition of task '" + *meta.partition_task + "'",
             tasks_[static_cast<std::size_t>(task)].version);
      return;
    }
    TaskParams& p = tasks_[static_cast<std::size_t>(task)];
    const std::string problem = check_params(msg, num_params_, p);
    if (!problem.empty()) {
      refuse(msg, problem, p.version);
      return;
    }
    if (p.known && p.learner_id != msg.learner_id)
      spdlog::warn("task {}: now following learner {:016x} (was {:016x})", msg.task, msg.learner_id, p.learner_id);
    std::copy(msg.theta.begin(), msg.theta.end(), p.theta.begin());
    p.version = msg.version;
    p.learner_id = msg.learner_id;
    p.publisher = meta.publisher;
    p.fresh_at = std::max(p.fresh_at, msg.stream_seq);
    p.publish_every = msg.publish_every;
    ++accepted_;
    if (!p.known) {
      p.known = true;
      p.fresh_at = std::max(msg.stream_seq, actor_.next_seq());  // a late joiner starts from the live stream
      spdlog::info("task {} joined the schedule at step {} (learner {:016x}, version {})", msg.task, actor_.next_seq(),
                   msg.learner_id, msg.version);
      record("joined", static_cast<std::size_t>(task));
    }
    actor_.set_params(static_cast<std::size_t>(task), p.theta.data(), p.version);
  }

  void refuse(const dds::PolicyParamsMsg& msg, const std::string& problem, std::uint32_t kept_version) {
    ++rejected_;
    // Individually at first, then every 100th: a misbehaving peer must not flood the log.
    if (rejected_ <= 20 || rejected_ % 100 == 0)
      spdlog::warn(
          "rejected parameters of task '{}' version {} from learner {:016x}: {}; keeping version {} ({} "
          "rejected so far)",
          msg.task, msg.version, msg.learner_id, problem, kept_version, rejected_);
  }

  void forget(std::size_t k) {
    tasks_[k].known = false;
    tasks_[k].fresh_at = 0;
    actor_.forget_params(k);
    spdlog::info("task {} left the schedule at step {} (learner {:016x} gone)", shape_.reward_names[k],
                 actor_.next_seq(), tasks_[k].learner_id);
    record("left", k);
  }

  void record(const char* event, std::size_t task) {
    events_.push_back({{"event", event}, {"task", shape_.reward_names[task]}, {"step", actor_.next_seq()}});
  }

  const EnvShape& shape_;
  std::size_t num_params_;
  BehaviorActor& actor_;
  dds::Reader<dds::PolicyParamsMsg>& reader_;
  std::vector<TaskParams> tasks_;
  std::uint64_t accepted_ = 0;
  std::uint64_t rejected_ = 0;
  nlohmann::json events_ = nlohmann::json::array();
};

}  // namespace

void ActorConfig::validate() const {
  if (switch_every == 0) throw InputError("--switch-every 0 is out of range (expected >= 1)");
  (void)BehaviorSchedule::parse(behavior, switch_every);
  (void)dds::parse_flow_mode(flow);
  if (batch < 1 || batch > 100000)
    throw InputError("--batch " + std::to_string(batch) + " is out of range (expected 1..100000)");
  if (domain < 0 || domain > dds::kMaxDomainId)
    throw InputError("--domain " + std::to_string(domain) + " is out of range (expected 0.." +
                     std::to_string(dds::kMaxDomainId) + ")");
  if (!std::isfinite(rate) || rate < 0.0)
    throw InputError("--rate " + std::to_string(rate) + " is out of range (expected >= 0; 0 = full speed)");
  if (!(gamma >= 0.0 && gamma < 1.0)) throw InputError("--gamma " + std::to_string(gamma) + " is out of range [0, 1)");
  if (!(status_period > 0.0 && status_period <= 3600.0))
    throw InputError("--status-period " + std::to_string(status_period) + " is out of range (0, 3600]");
  if (!std::filesystem::is_regular_file(profiles))
    throw InputError("--profiles '" + profiles + "' is not a readable file");
}

std::string ActorConfig::to_json() const {
  nlohmann::json j;
  j["env"] = env.env;
  j["maze"] = env.maze_file;
  j["features"] = env.features;
  j["crawler_config"] = env.crawler_file;
  j["behavior"] = behavior;
  j["switch_every"] = switch_every;
  j["flow"] = flow;
  j["batch"] = batch;
  j["steps"] = steps;
  j["domain"] = domain;
  j["profiles"] = profiles;
  j["seed"] = seed;
  j["wait_learners"] = wait_learners;
  j["rate"] = rate;
  j["max_lag"] = max_lag;
  j["gamma"] = gamma;
  j["actor_id"] = actor_id;
  j["status_period"] = status_period;
  j["out"] = out;
  return j.dump();
}

ActorService::ActorService(ActorConfig config) : config_(std::move(config)) { config_.validate(); }

int ActorService::Run() {
  const std::string config_text = load_env_config(config_.env);
  const std::unique_ptr<Policy> policy = make_policy(config_.env.env, config_text);
  const BehaviorSchedule schedule = BehaviorSchedule::parse(config_.behavior, config_.switch_every);
  const dds::FlowMode flow = dds::parse_flow_mode(config_.flow);
  const std::uint64_t actor_id = config_.actor_id ? config_.actor_id : service::derive_process_id();
  const auto epoch = service::derive_epoch();  // new at every start, even within one second
  BehaviorActor actor(
      make_environment(config_.env.env, config_text, stream_seed(config_.seed, 0, Stream::kEnvironment)), *policy,
      schedule, stream_seed(config_.seed, 0, Stream::kActor), actor_id, epoch);
  const EnvShape shape = actor.shape();
  const std::size_t num_tasks = shape.reward_names.size();
  const std::size_t num_params = policy->num_params();
  spdlog::info("actor {:016x} epoch {}: {} ({} tasks, {} parameters per task), config {}", actor_id, epoch, shape.name,
               num_tasks, num_params, config_.to_json());

  dds::ParticipantConfig participant_config;
  participant_config.domain = config_.domain;
  participant_config.profiles_file = config_.profiles;
  participant_config.name = "chorus-actor";
  dds::Participant participant(participant_config);
  dds::Notifier notifier;
  auto spec_writer = participant.env_spec_writer();
  auto batch_writer = participant.transition_writer(flow);
  auto eos_writer = participant.end_of_stream_writer();
  auto status_writer = participant.actor_status_writer();
  auto params_reader = participant.params_reader(&notifier, shape.reward_names);  // one reader per task partition

  dds::EnvSpecMsg spec;
  spec.actor_id = actor_id;
  spec.epoch = epoch;
  spec.shape = shape;
  spec.config_text = config_text;
  spec.gamma = config_.gamma;
  spec.behavior = schedule.to_string();
  spec.switch_every = config_.switch_every;
  spec.flow = dds::to_string(flow);
  spec.seed = config_.seed;
  spec.planned_steps = config_.steps;
  spec.batch_size = config_.batch;
  if (!spec_writer->write(spec)) throw dds::DdsError("cannot publish the EnvSpec");

  BehaviorParams params(shape, num_params, actor, *params_reader);

  // Start once the requested learners are matched and have published their parameters.
  const auto wait_start = Clock::now();
  auto last_wait_log = wait_start;
  const std::size_t wanted_known = std::min<std::size_t>(config_.wait_learners, num_tasks);
  while (!stop_.load()) {
    params.poll();
    const bool matched = static_cast<std::uint32_t>(batch_writer->matched()) >= config_.wait_learners;
    if (matched && params.known_count() >= wanted_known) break;
    if (Clock::now() - last_wait_log > std::chrono::seconds(5)) {
      last_wait_log = Clock::now();
      spdlog::info("waiting for learners: {} of {} matched, {} tasks with parameters", batch_writer->matched(),
                   config_.wait_learners, params.known_count());
    }
    notifier.wait_for(std::chrono::milliseconds(20));
  }
  // Learners already listening (e.g. for a replaced actor) must know this stream before it starts.
  if (!spec_writer->wait_for_acknowledgments(std::chrono::seconds(5)))
    spdlog::warn("not every matched learner acknowledged the EnvSpec within 5 s");
  if (config_.wait_learners > 0)
    spdlog::info("{} learners matched after {:.2f} s; stepping", batch_writer->matched(), seconds_since(wait_start));

  TransitionBatch batch;
  actor.begin_batch(batch);
  batch.reserve(config_.batch);
  std::map<std::int32_t, std::uint64_t> steps_by_policy;
  std::uint64_t batches_written = 0;
  std::uint64_t write_failures = 0;
  double blocked_seconds = 0.0;
  double max_write_seconds = 0.0;
  double lag_wait_seconds = 0.0;
  std::vector<double> window_reward(num_tasks, 0.0);
  std::uint64_t window_steps = 0;
  std::uint64_t window_start_seq = 0;
  const auto run_start = Clock::now();
  auto window_start = run_start;
  auto next_status = run_start;
  const auto step_interval =
      config_.rate > 0 ? std::chrono::duration<double>(1.0 / config_.rate) : std::chrono::duration<double>(0.0);
  auto next_step_time = run_start;
  std::int32_t last_policy = kInitialPolicy - 1;

  auto publish_status = [&](bool finished) {
    const double elapsed = seconds_since(window_start);
    dds::ActorStatusMsg status;
    status.actor_id = actor_id;
    status.epoch = epoch;
    status.env_name = shape.name;
    status.behavior = spec.behavior;
    status.flow = spec.flow;
    status.steps = actor.next_seq();
    status.steps_per_second = elapsed > 0 ? static_cast<double>(actor.next_seq() - window_start_seq) / elapsed : 0.0;
    status.current_policy = actor.current_policy();
    status.known_tasks = params.known_tasks();
    status.matched_learners = static_cast<std::uint32_t>(batch_writer->matched());
    status.batches_written = batches_written;
    status.write_failures = write_failures;
    status.blocked_seconds = blocked_seconds;
    status.params_accepted = params.accepted();
    status.params_rejected = params.rejected();
    for (double r : window_reward)
      status.avg_reward.push_back(window_steps ? r / static_cast<double>(window_steps) : 0.0);
    status.finished = finished;
    status_writer->write(status);
    std::fill(window_reward.begin(), window_reward.end(), 0.0);
    window_steps = 0;
    window_start_seq = actor.next_seq();
    window_start = Clock::now();
    return status;
  };

  std::uint64_t stream_end = 0;  // steps in the published stream (what EndOfStream announces)
  auto send_batch = [&] {
    if (batch.size() == 0) return;
    const auto batch_start = Clock::now();
    bool warned = false;
    for (;;) {
      const auto write_start = Clock::now();
      const bool ok = batch_writer->write(batch);
      const double took = seconds_since(write_start);
      blocked_seconds += took;
      max_write_seconds = std::max(max_write_seconds, took);
      if (ok) break;
      ++write_failures;
      if (flow == dds::FlowMode::kRealtime) {
        spdlog::warn("dropped batch at step {} (write refused)", batch.first_seq);
        break;
      }
      // Lossless: a full history means a learner is behind; that is normal flow control,
      // worth a warning only when one batch waits long (a stalled or dead learner).
      if (!warned && seconds_since(batch_start) > 2.0) {
        warned = true;
        spdlog::warn("lossless: batch at step {} waiting {:.1f} s for the slowest of {} learners", batch.first_seq,
                     seconds_since(batch_start), batch_writer->matched());
      }
      params.poll();  // a dead learner unmatches here
      if (stop_.load()) {
        // Stopped while a learner holds the stream back: this batch never enters it, and the
        // end of stream must not announce it (lossless learners would wait for it).
        spdlog::warn("stopped: batch at step {} ({} steps) not sent", batch.first_seq, batch.size());
        return;
      }
    }
    ++batches_written;
    stream_end = batch.first_seq + batch.size();  // realtime: also when dropped (the learners see the gap)
  };

  // Lossless with --max-lag: the behavior never follows parameters older than max_lag steps.
  auto wait_for_fresh_params = [&] {
    const auto wait_start_time = Clock::now();
    bool warned = false;
    for (;;) {
      params.poll();
      if (!params.stale(actor.next_seq(), config_.max_lag, config_.batch) || stop_.load()) break;
      if (!warned && seconds_since(wait_start_time) > 2.0) {
        warned = true;
        spdlog::warn("step {}: waiting {:.1f} s for parameters newer than --max-lag {} steps", actor.next_seq(),
                     seconds_since(wait_start_time), config_.max_lag);
      }
      notifier.wait_for(std::chrono::milliseconds(5));
    }
    lag_wait_seconds += seconds_since(wait_start_time);
  };

  while (!stop_.load() && (config_.steps == 0 || actor.next_seq() < config_.steps)) {
    if (config_.max_lag > 0 && flow == dds::FlowMode::kLossless)
      wait_for_fresh_params();
    else
      params.poll();
    actor.begin_batch(batch);
    for (std::uint32_t i = 0; i < config_.batch && (config_.steps == 0 || actor.next_seq() < config_.steps); ++i) {
      if (config_.rate > 0) {
        next_step_time += std::chrono::duration_cast<Clock::duration>(step_interval);
        std::this_thread::sleep_until(next_step_time);
      }
      actor.step(batch);
      const std::int32_t acted = actor.current_policy();
      ++steps_by_policy[acted];
      if (acted != last_policy) {
        spdlog::debug("step {}: behavior {}", actor.next_seq() - 1, policy_name(acted, shape));
        last_policy = acted;
      }
      const double* r = batch.reward(batch.size() - 1);
      for (std::size_t k = 0; k < num_tasks; ++k) window_reward[k] += r[k];
      ++window_steps;
      if (stop_.load()) break;
    }
    send_batch();
    if (Clock::now() >= next_status) {
      const dds::ActorStatusMsg status = publish_status(false);
      spdlog::info("step {} {:.0f} steps/s behavior {} tasks {} learners {} blocked {:.1f}s", status.steps,
                   status.steps_per_second, policy_name(status.current_policy, shape), status.known_tasks.size(),
                   status.matched_learners, status.blocked_seconds);
      next_status += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.status_period));
      if (next_status < Clock::now()) next_status = Clock::now();
    }
  }
  const double run_seconds = seconds_since(run_start);
  const bool completed = config_.steps != 0 && actor.next_seq() >= config_.steps;

  // The stream is over (finished or stopped): say so, and let reliable data drain.
  dds::EndOfStreamMsg eos;
  eos.actor_id = actor_id;
  eos.epoch = epoch;
  eos.total_steps = stream_end;
  eos_writer->write(eos);
  publish_status(true);
  const bool drained = batch_writer->wait_for_acknowledgments(std::chrono::seconds(30)) &&
                       eos_writer->wait_for_acknowledgments(std::chrono::seconds(10));
  if (!drained) spdlog::warn("not every learner acknowledged the end of the stream");
  spdlog::info("{} after {} steps in {:.2f} s ({:.0f} steps/s), {} batches, {} write failures, blocked {:.2f} s",
               completed ? "finished" : "stopped", stream_end, run_seconds,
               run_seconds > 0 ? static_cast<double>(stream_end) / run_seconds : 0.0, batches_written,
               write_failures, blocked_seconds);

  if (!config_.out.empty()) {
    std::filesystem::create_directories(config_.out);
    nlohmann::json j;
    j["actor_id"] = actor_id;
    j["epoch"] = epoch;
    j["env"] = shape.name;
    j["behavior"] = spec.behavior;
    j["flow"] = spec.flow;
    j["seed"] = config_.seed;
    j["steps"] = stream_end;
    j["steps_unsent"] = actor.next_seq() - stream_end;
    j["completed"] = completed;
    j["seconds"] = run_seconds;
    j["steps_per_second"] = run_seconds > 0 ? static_cast<double>(stream_end) / run_seconds : 0.0;
    j["batches_written"] = batches_written;
    j["write_failures"] = write_failures;
    j["blocked_seconds"] = blocked_seconds;
    j["max_write_seconds"] = max_write_seconds;
    j["lag_wait_seconds"] = lag_wait_seconds;
    j["max_lag"] = config_.max_lag;
    j["params_accepted"] = params.accepted();
    j["params_rejected"] = params.rejected();
    j["schedule_events"] = params.events();
    nlohmann::json by_policy = nlohmann::json::object();
    for (const auto& [id, n] : steps_by_policy) by_policy[policy_name(id, shape)] = n;
    j["steps_by_policy"] = by_policy;
    j["drained"] = drained;
    const std::string path = config_.out + "/actor.json";
    std::ofstream(path) << j.dump(2) << '\n';
    spdlog::info("wrote {}", path);
  }
  return 0;
}

}  // namespace chorus
