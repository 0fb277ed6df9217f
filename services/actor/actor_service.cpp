#include "actor_service.hpp"

#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <nlohmann/json.hpp>
#include <thread>

#include "chorus/actor.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/random.hpp"
#include "chorus/version.hpp"
#include "batch_sender.hpp"
#include "behavior_params.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/app/support.hpp"

namespace chorus {
namespace {

using app::Clock;
using app::seconds_since;

/// The actor's PolicyParams readers: one per task partition of the environment's tasks, one
/// per task a learner adds (a reward expression), and a wildcard reader of every task
/// partition that only discovers those new tasks. It never feeds parameters itself: a task's
/// parameters count only from its own partition's reader, so the partition check (and the
/// security permissions, which grant partitions) apply to new tasks unchanged.
class ParamsReaders {
 public:
  ParamsReaders(dds::Participant& participant, dds::Notifier* notifier, const std::vector<std::string>& tasks)
      : participant_(participant), notifier_(notifier), subscribed_(tasks.begin(), tasks.end()) {
    readers_.push_back(participant_.params_reader(notifier_, tasks));
    discovery_ = participant_.params_reader(notifier_);
  }
  /// Feeds every waiting sample of the task partitions to `params`; a sample of a task not yet
  /// read opens a reader of that task's partition (its latest sample arrives there: TRANSIENT_LOCAL).
  void poll(BehaviorParams& params) {
    for (auto& reader : readers_) params.poll(*reader);
    dds::PolicyParamsMsg msg;
    dds::SampleMeta meta;
    while (discovery_->take(msg, &meta)) {
      if (!meta.valid_data || subscribed_.count(msg.task) || !dds::is_partition_safe(msg.task) ||
          subscribed_.size() >= static_cast<std::size_t>(kMaxPolicyId))
        continue;
      subscribed_.insert(msg.task);
      readers_.push_back(participant_.params_reader(notifier_, {msg.task}));
      spdlog::info("a learner publishes task {}, which this environment lacks: reading its partition", msg.task);
    }
    (void)discovery_->take_lost_publishers();  // departures come through the task's own reader
  }

 private:
  dds::Participant& participant_;
  dds::Notifier* notifier_;
  std::set<std::string> subscribed_;
  std::vector<std::unique_ptr<dds::Reader<dds::PolicyParamsMsg>>> readers_;
  std::unique_ptr<dds::Reader<dds::PolicyParamsMsg>> discovery_;
};

}  // namespace

void ActorConfig::apply_preset(const CLI::App& parsed) {
  apply_preset_spread(spread, preset_scope(env), preset, given_field_keys(parsed, spread));
}

void ActorConfig::validate() const {
  check_fields(*this);  // ranges, in list order (--switch-every first)
  (void)find_preset(preset);
  (void)BehaviorSchedule::parse(behavior, switch_every);
  spread.validate();
  (void)dds::parse_flow_mode(flow);
  dds.validate(dds::kMaxDomainId);
  dds::check_system_name(dds.system);
}

std::string ActorConfig::to_json() const { return fields_json(*this).dump(); }

namespace {

/// The EnvSpec an actor announces for its stream.
dds::EnvSpecMsg make_spec(const ActorConfig& config, const BehaviorActor& actor, const std::string& config_text,
                          const BehaviorSchedule& schedule, dds::FlowMode flow, std::uint64_t actor_id,
                          std::uint32_t epoch) {
  dds::EnvSpecMsg spec;
  spec.actor_id = actor_id;
  spec.epoch = epoch;
  spec.shape = actor.shape();
  spec.config_text = config_text;
  spec.gamma = config.gamma;
  spec.behavior = schedule.to_string();
  spec.switch_every = config.switch_every;
  spec.flow = dds::to_string(flow);
  spec.seed = config.seed;
  spec.planned_steps = config.steps;
  spec.batch_size = config.batch;
  return spec;
}

dds::ParticipantConfig participant_config(const ActorConfig& config) {
  dds::ParticipantConfig out;
  out.domain = config.dds.domain;
  out.profiles_file = config.dds.profiles;
  out.name = "chorus-actor";
  out.system = config.dds.system;
  out.data_sharing = config.dds.data_sharing_allowed();
  return out;
}

/// One actor at work: its BehaviorActor, endpoints, behavior parameters and batch sender.
class ActorRun {
 public:
  /// Builds the environment (unless `given`), joins the domain and announces the EnvSpec;
  /// `stop` ends the run.
  ActorRun(const ActorConfig& config, std::unique_ptr<Environment> given, const std::atomic<bool>& stop,
           dds::Notifier& notifier);
  /// Waits for the learners, steps until done, stopped or the environment fails, ends the
  /// stream; the exit code.
  int run();
  /// The environment's error that ended the stream (empty: none).
  const std::string& failure() const { return failure_; }

 private:
  void wait_for_learners();
  void step_batch();
  void send_batch();
  void wait_for_fresh_params();
  void report_status();
  dds::ActorStatusMsg publish_status(bool finished);
  bool done() const { return config_.steps != 0 && actor_.next_seq() >= config_.steps; }
  void finish();
  nlohmann::json summary(double run_seconds, bool drained) const;

  const ActorConfig& config_;
  const std::atomic<bool>& stop_;
  dds::Notifier& notifier_;
  const std::string env_name_;
  const std::string config_text_;
  const std::unique_ptr<Policy> policy_;
  const BehaviorSchedule schedule_;
  const dds::FlowMode flow_;
  const std::uint64_t actor_id_;
  const std::uint32_t epoch_;
  BehaviorActor actor_;
  const EnvShape shape_;
  const dds::EnvSpecMsg spec_;  ///< before the transition writer: its batch size and dims pick the type
  dds::Participant participant_;
  std::unique_ptr<dds::Writer<dds::EnvSpecMsg>> spec_writer_;
  std::unique_ptr<dds::Writer<TransitionBatch>> batch_writer_;
  std::unique_ptr<dds::Writer<dds::EndOfStreamMsg>> eos_writer_;
  std::unique_ptr<dds::Writer<dds::ActorStatusMsg>> status_writer_;
  ParamsReaders params_readers_;
  BehaviorParams params_;
  BatchSender sender_;
  TransitionBatch batch_;
  std::map<std::int32_t, std::uint64_t> steps_by_policy_;
  std::int32_t last_policy_ = kInitialPolicy - 1;
  std::string failure_;
  double lag_wait_seconds_ = 0.0;
  std::uint64_t max_params_lag_ = 0;  ///< largest BehaviorParams::lag() at a batch start
  double behavior_lag_sum_ = 0.0;     ///< Σ over steps of the acting θ's age (BehaviorParams::lag_of)
  std::vector<double> window_reward_;
  std::uint64_t window_steps_ = 0;
  std::uint64_t window_start_seq_ = 0;
  Clock::time_point run_start_;
  Clock::time_point window_start_;
  Clock::time_point next_step_time_;
};

ActorRun::ActorRun(const ActorConfig& config, std::unique_ptr<Environment> given, const std::atomic<bool>& stop,
                   dds::Notifier& notifier)
    : config_(config),
      stop_(stop),
      notifier_(notifier),
      env_name_(given ? given->shape().name : config.env.env),
      config_text_(given ? given->config_text() : load_env_config(config.env)),
      policy_(make_policy(env_name_, config_text_)),
      schedule_(BehaviorSchedule::parse(config.behavior, config.switch_every)),
      flow_(dds::parse_flow_mode(config.flow)),
      actor_id_(config.actor_id ? config.actor_id : app::derive_process_id()),
      epoch_(app::derive_epoch()),  // new at every start, even within one second
      actor_(given ? std::move(given)
                   : make_environment(env_name_, config_text_, stream_seed(config.seed, 0, Stream::kEnvironment)),
             *policy_, schedule_, stream_seed(config.seed, 0, Stream::kActor), actor_id_, epoch_),
      shape_(actor_.shape()),
      spec_(make_spec(config, actor_, config_text_, schedule_, flow_, actor_id_, epoch_)),
      participant_(participant_config(config)),
      spec_writer_(participant_.env_spec_writer()),
      batch_writer_(participant_.transition_writer(flow_, &notifier_, &spec_)),
      eos_writer_(participant_.end_of_stream_writer()),
      status_writer_(participant_.actor_status_writer()),
      params_readers_(participant_, &notifier_, shape_.reward_names),
      params_(shape_, policy_->num_params(), actor_),
      sender_([this](const TransitionBatch& b) { return batch_writer_->write(b); },
              flow_ == dds::FlowMode::kLossless),
      window_reward_(shape_.reward_names.size(), 0.0) {
  spdlog::info("actor {:016x} epoch {}: {} ({} tasks, {} parameters per task), config {}", actor_id_, epoch_,
               shape_.name, shape_.reward_names.size(), policy_->num_params(), config_.to_json());
  spdlog::info("transition stream: {}", batch_writer_->data_sharing()
                                           ? "bounded type, Fast DDS data sharing with learners on this host"
                                           : "unbounded type, transports only");
  actor_.widen_behavior(config_.spread.spread(), config_.spread.from);
  if (!spec_writer_->write(spec_)) throw dds::DdsError("cannot publish the EnvSpec");
}

// Start once the requested learners are matched and have published their parameters.
void ActorRun::wait_for_learners() {
  const auto wait_start = Clock::now();
  app::PeriodicDeadline wait_log(5.0, wait_start + app::seconds(5.0));
  // Monitors and dashboards see the waiting actor (0 steps, its matched learners) meanwhile.
  app::PeriodicDeadline status_due(config_.dds.status_period, wait_start);
  const std::size_t wanted_known = std::min<std::size_t>(config_.wait_learners, shape_.reward_names.size());
  while (!stop_.load()) {  // woken by a match (transition writer), parameters (reader) and Stop()
    params_readers_.poll(params_);
    const bool matched = static_cast<std::uint32_t>(batch_writer_->matched()) >= config_.wait_learners;
    if (matched && params_.known_count() >= wanted_known) break;
    if (wait_log.due(Clock::now()))
      spdlog::info("waiting for learners: {} of {} matched, {} tasks with parameters", batch_writer_->matched(),
                   config_.wait_learners, params_.known_count());
    if (status_due.due(Clock::now())) publish_status(false);
    notifier_.wait_for(app::time_until(std::min(wait_log.next(), status_due.next())));
  }
  // Learners already listening (e.g. for a replaced actor) must know this stream before it starts.
  if (!spec_writer_->wait_for_acknowledgments(std::chrono::seconds(5)))
    spdlog::warn("not every matched learner acknowledged the EnvSpec within 5 s");
  if (config_.wait_learners > 0)
    spdlog::info("{} learners matched after {:.2f} s; stepping", batch_writer_->matched(), seconds_since(wait_start));
}

void ActorRun::step_batch() {
  const auto step_interval =
      std::chrono::duration<double>(config_.rate > 0 ? 1.0 / config_.rate : 0.0);
  actor_.begin_batch(batch_);
  for (std::uint32_t i = 0; i < config_.batch && !done(); ++i) {
    if (config_.rate > 0) {
      // A robot does not make up for a stall (a blocked write, SIGSTOP) with a burst: at most
      // kPacingDebt of lateness is caught up, so short scheduling delays keep the mean rate.
      constexpr auto kPacingDebt = std::chrono::milliseconds(50);
      next_step_time_ = std::max(next_step_time_ + std::chrono::duration_cast<Clock::duration>(step_interval),
                                 Clock::now() - kPacingDebt);
      std::this_thread::sleep_until(next_step_time_);
    }
    actor_.step(batch_);
    const std::int32_t acted = actor_.current_policy();
    ++steps_by_policy_[acted];
    behavior_lag_sum_ += static_cast<double>(params_.lag_of(acted, actor_.next_seq() - 1));
    // --params-every: newer parameters act from the next step on (each step logs its version).
    if (config_.params_every > 0 && actor_.next_seq() % config_.params_every == 0) params_readers_.poll(params_);
    if (acted != last_policy_) {
      spdlog::debug("step {}: behavior {}", actor_.next_seq() - 1, params_.task_name(acted));
      last_policy_ = acted;
    }
    const double* r = batch_.reward(batch_.size() - 1);
    for (std::size_t k = 0; k < window_reward_.size(); ++k) window_reward_[k] += r[k];
    ++window_steps_;
    if (stop_.load()) break;
  }
}

void ActorRun::send_batch() {
  bool warned = false;
  const bool sent = sender_.send(batch_, [&](double waited) {
    // Lossless: a full history means a learner is behind; that is normal flow control,
    // worth a warning only when one batch waits long (a stalled or dead learner).
    if (!warned && waited > 2.0) {
      warned = true;
      spdlog::warn("lossless: batch at step {} waiting {:.1f} s for the slowest of {} learners", batch_.first_seq,
                   waited, batch_writer_->matched());
    }
    params_readers_.poll(params_);  // a dead learner unmatches here
    return !stop_.load();
  });
  // Stopped while a learner holds the stream back: this batch never enters it, and the end
  // of stream must not announce it (lossless learners would wait for it).
  if (!sent) spdlog::warn("stopped: batch at step {} ({} steps) not sent", batch_.first_seq, batch_.size());
}

// Lossless with --max-lag: the behavior never follows parameters older than max_lag steps.
void ActorRun::wait_for_fresh_params() {
  const auto wait_start = Clock::now();
  const auto warn_at = wait_start + app::seconds(2.0);
  bool warned = false;
  for (;;) {  // woken by parameters (reader) and Stop()
    params_readers_.poll(params_);
    if (!params_.stale(actor_.next_seq(), config_.max_lag, config_.batch) || stop_.load()) break;
    if (!warned && Clock::now() >= warn_at) {
      warned = true;
      spdlog::warn("step {}: waiting {:.1f} s for parameters newer than --max-lag {} steps", actor_.next_seq(),
                   seconds_since(wait_start), config_.max_lag);
    }
    notifier_.wait_for(warned ? std::chrono::milliseconds(1000) : app::time_until(warn_at));
  }
  lag_wait_seconds_ += seconds_since(wait_start);
}

dds::ActorStatusMsg ActorRun::publish_status(bool finished) {
  const double elapsed = seconds_since(window_start_);
  dds::ActorStatusMsg status;
  status.actor_id = actor_id_;
  status.epoch = epoch_;
  status.env_name = shape_.name;
  status.behavior = spec_.behavior;
  status.flow = spec_.flow;
  status.steps = actor_.next_seq();
  status.steps_per_second = elapsed > 0 ? static_cast<double>(actor_.next_seq() - window_start_seq_) / elapsed : 0.0;
  status.current_policy = actor_.current_policy();
  status.known_tasks = params_.known_tasks();
  status.matched_learners = static_cast<std::uint32_t>(batch_writer_->matched());
  status.batches_written = sender_.batches_written();
  status.write_failures = sender_.write_failures();
  status.blocked_seconds = sender_.blocked_seconds();
  status.params_accepted = params_.accepted();
  status.params_rejected = params_.rejected();
  status.params_foreign = params_.foreign();
  for (double r : window_reward_)
    status.avg_reward.push_back(window_steps_ ? r / static_cast<double>(window_steps_) : 0.0);
  status.finished = finished;
  status.version = version_id();
  status_writer_->write(status);
  std::fill(window_reward_.begin(), window_reward_.end(), 0.0);
  window_steps_ = 0;
  window_start_seq_ = actor_.next_seq();
  window_start_ = Clock::now();
  return status;
}

void ActorRun::report_status() {
  const dds::ActorStatusMsg status = publish_status(false);
  spdlog::info("step {} {:.0f} steps/s behavior {} tasks {} learners {} blocked {:.1f}s", status.steps,
               status.steps_per_second, params_.task_name(status.current_policy), status.known_tasks.size(),
               status.matched_learners, status.blocked_seconds);
}

int ActorRun::run() {
  wait_for_learners();
  actor_.begin_batch(batch_);
  batch_.reserve(config_.batch);
  run_start_ = window_start_ = next_step_time_ = Clock::now();
  app::PeriodicDeadline status_due(config_.dds.status_period, run_start_);
  try {
    while (!stop_.load() && !done()) {
      if (config_.max_lag > 0 && flow_ == dds::FlowMode::kLossless)
        wait_for_fresh_params();
      else
        params_readers_.poll(params_);
      max_params_lag_ = std::max(max_params_lag_, params_.lag(actor_.next_seq()));
      step_batch();
      send_batch();
      if (status_due.due(Clock::now())) report_status();
    }
  } catch (const EnvironmentFailure& e) {
    failure_ = e.what();
    spdlog::error("the environment failed at step {}: {}; ending the stream", actor_.next_seq(), failure_);
    send_batch();  // the whole steps before the failure
  }
  finish();
  return failure_.empty() ? 0 : 1;
}

nlohmann::json ActorRun::summary(double run_seconds, bool drained) const {
  const std::uint64_t stream_end = sender_.stream_end();
  nlohmann::json j;
  j["chorus_version"] = version_json();
  j["actor_id"] = actor_id_;
  j["epoch"] = epoch_;
  j["env"] = shape_.name;
  j["behavior"] = spec_.behavior;
  j["flow"] = spec_.flow;
  j["seed"] = config_.seed;
  j["steps"] = stream_end;
  j["steps_unsent"] = actor_.next_seq() - stream_end;
  j["completed"] = done();
  j["seconds"] = run_seconds;
  j["steps_per_second"] = run_seconds > 0 ? static_cast<double>(stream_end) / run_seconds : 0.0;
  j["batches_written"] = sender_.batches_written();
  j["write_failures"] = sender_.write_failures();
  j["blocked_seconds"] = sender_.blocked_seconds();
  j["max_write_seconds"] = sender_.max_write_seconds();
  j["lag_wait_seconds"] = lag_wait_seconds_;
  j["max_lag"] = config_.max_lag;
  j["max_params_lag_steps"] = max_params_lag_;
  j["params_every"] = config_.params_every;
  j["preset"] = config_.preset;  // the preset the behavior spread started from
  j["behavior_spread"] = fields_json(config_.spread);
  j["behavior_spread"]["widened_steps"] = actor_.widened_steps();
  // The mean age, in steps, of the θ each step acted with (0 for steps of the initial policy).
  j["mean_behavior_lag_steps"] = actor_.next_seq() ? behavior_lag_sum_ / static_cast<double>(actor_.next_seq()) : 0.0;
  j["params_accepted"] = params_.accepted();
  j["params_rejected"] = params_.rejected();
  j["params_foreign"] = params_.foreign();
  j["params_switches"] = params_.switches();
  j["params_outranked"] = params_.outranked();
  j["schedule_events"] = params_.events();
  nlohmann::json by_policy = nlohmann::json::object();
  for (const auto& [id, n] : steps_by_policy_) by_policy[params_.task_name(id)] = n;
  j["steps_by_policy"] = by_policy;
  j["drained"] = drained;
  j["environment_error"] = failure_.empty() ? nlohmann::json(nullptr) : nlohmann::json(failure_);
  return j;
}

// The stream is over (finished or stopped): say so, and let reliable data drain.
void ActorRun::finish() {
  const double run_seconds = seconds_since(run_start_);
  const std::uint64_t stream_end = sender_.stream_end();
  dds::EndOfStreamMsg eos;
  eos.actor_id = actor_id_;
  eos.epoch = epoch_;
  eos.total_steps = stream_end;
  eos_writer_->write(eos);
  publish_status(true);
  const bool drained = batch_writer_->wait_for_acknowledgments(std::chrono::seconds(30)) &&
                       eos_writer_->wait_for_acknowledgments(std::chrono::seconds(10));
  if (!drained) spdlog::warn("not every learner acknowledged the end of the stream");
  spdlog::info("{} after {} steps in {:.2f} s ({:.0f} steps/s), {} batches, {} write failures, blocked {:.2f} s",
               done() ? "finished" : "stopped", stream_end, run_seconds,
               run_seconds > 0 ? static_cast<double>(stream_end) / run_seconds : 0.0, sender_.batches_written(),
               sender_.write_failures(), sender_.blocked_seconds());
  if (config_.out.empty()) return;
  std::filesystem::create_directories(config_.out);
  const std::string path = config_.out + "/actor.json";
  std::ofstream(path) << summary(run_seconds, drained).dump(2) << '\n';
  spdlog::info("wrote {}", path);
}

}  // namespace

ActorService::ActorService(ActorConfig config, std::unique_ptr<Environment> environment)
    : config_(std::move(config)), environment_(std::move(environment)) {
  config_.validate();
}

int ActorService::Run() {
  ActorRun run(config_, std::move(environment_), stop_, notifier_);
  const int code = run.run();
  failure_ = run.failure();
  return code;
}

}  // namespace chorus
