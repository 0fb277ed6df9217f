#include "learner_service.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "chorus/checkpoint.hpp"
#include "chorus/json_io.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/experiment.hpp"
#include "chorus/learner.hpp"
#include "chorus/random.hpp"
#include "chorus/reward_expression.hpp"
#include "chorus/registry.hpp"
#include "chorus/version.hpp"
#include "actor_follower.hpp"
#include "chorus/dds/recorded_stream.hpp"
#include "chorus/mcap.hpp"
#include "chorus/cadence.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/app/support.hpp"

namespace chorus {
namespace {

using app::Clock;
using app::seconds_since;

using app::join;

/// What a learner builds from an actor's EnvSpec.
struct ServedSpec {
  EnvShape shape;                        ///< the stream's shape; with --reward one more channel, the task
  std::size_t task = 0;                  ///< reward channel learned
  std::optional<RewardExpression> reward;  ///< --reward: computes channel `task` from each step's signals
  std::unique_ptr<Policy> policy;        ///< the policy family (same as the actor's)
  std::unique_ptr<Evaluator> evaluator;  ///< on the learner's own environment copy, or the stream's estimate
  dds::FlowMode flow = dds::FlowMode::kLossless;
  LearnerOptions options;  ///< in force (γ from the EnvSpec unless --gamma)
};

/// The --reward expression over the stream's signals; throws InputError when the task name is
/// one of the stream's channels, the stream has no signals or the expression does not parse.
RewardExpression reward_of(const LearnerConfig& config, const EnvShape& shape) {
  if (shape.task_index(config.task) >= 0)
    throw InputError("--task " + config.task + " is one of the stream's reward channels; a --reward task needs a new name");
  if (shape.signal_names.empty())
    throw InputError("--reward: the stream carries no raw signals (an actor or recording of a build before them); "
                     "a task the actor never had cannot be learned from it");
  return RewardExpression(config.reward, shape.signal_names);
}

/// Builds the learner's side of `spec`; throws InputError when it cannot serve it (unknown
/// task, an environment this build lacks, shapes that disagree with the announced ones).
ServedSpec serve(const LearnerConfig& config, const dds::EnvSpecMsg& spec) {
  const EnvShape& shape = spec.shape;
  ServedSpec served;
  served.shape = shape;
  const int task_index = shape.task_index(config.task);
  if (!config.reward.empty()) {
    served.reward = reward_of(config, shape);
    served.task = shape.reward_names.size();
    served.shape.reward_names.push_back(config.task);
  } else if (task_index < 0) {
    throw InputError("task '" + config.task + "' is not one of its reward channels (expected one of: " +
                     join(shape.reward_names) + "; a new task needs --reward EXPR)");
  } else {
    served.task = static_cast<std::size_t>(task_index);
  }
  const EnvShape own = env_shape(shape.name, spec.config_text);
  if (own.observation_dim != shape.observation_dim || own.action_dim != shape.action_dim ||
      own.num_actions != shape.num_actions || own.num_states != shape.num_states ||
      own.reward_names != shape.reward_names)
    throw InputError("the environment built from its configuration has other shapes than announced");
  served.policy = make_policy(shape.name, spec.config_text);
  EvalOptions eval;
  eval.rollout_steps = config.eval_steps;
  eval.seed = stream_seed(spec.seed, 0, Stream::kEvaluation);
  served.evaluator = served.reward ? make_reward_evaluator(shape.name, spec.config_text, *served.policy, eval,
                                                           reward_of(config, shape))
                                   : make_evaluator(shape.name, spec.config_text, *served.policy, eval);
  served.flow = dds::parse_flow_mode(spec.flow);
  served.options = config.learner.resolve(shape.name);
  if (!config.gamma_given) served.options.gamma = spec.gamma;
  served.options.mode = parse_learner_mode(config.mode);
  served.options.validate();
  return served;
}

}  // namespace

void LearnerConfig::validate() const {
  if (task.empty()) throw InputError("--task must name a reward channel of the actor's EnvSpec");
  (void)dds::task_partition(task);  // the task's parameters go to its own DDS partition
  (void)parse_learner_mode(mode);
  (void)learner.resolve("maze");  // ranges of the learner options (the α default is resolved later)
  check_fields(*this);
  dds.validate(dds::kMaxDomainId);
  dds::check_system_name(dds.system);
  if (offline && history.empty()) throw InputError("--offline needs --history PATH... (the recording to learn)");
  if (!history.empty()) (void)dds::expand_recording_paths(history, "--history");
}

std::string LearnerConfig::to_json() const { return fields_json(*this).dump(); }

namespace {

/// Reads --checkpoint when it exists and checks its task and that its directory is writable
/// (so a corrupt or misplaced checkpoint is a clear error at start); throws InputError.
std::optional<LearnerCheckpoint> read_checkpoint(const LearnerConfig& config) {
  std::optional<LearnerCheckpoint> resumed;
  if (config.checkpoint.empty()) return resumed;
  if (std::filesystem::exists(config.checkpoint)) resumed = load_checkpoint(config.checkpoint);
  if (resumed && resumed->task != config.task)
    throw InputError(config.checkpoint + ": a checkpoint of task '" + resumed->task + "', not '" + config.task + "'");
  const std::filesystem::path dir = std::filesystem::absolute(config.checkpoint).parent_path();
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError(config.checkpoint + ": the directory " + dir.string() + " is not writable");
  return resumed;
}

/// An EnvSpec and the writer that announced it.
struct AnnouncedSpec {
  dds::EnvSpecMsg spec;
  std::uint64_t publisher = 0;
};

/// The first EnvSpec (of --actor-id when given) within --wait-timeout; none when stopped or
/// timed out.
std::optional<AnnouncedSpec> wait_for_spec(const LearnerConfig& config, dds::Reader<dds::EnvSpecMsg>& reader,
                                           dds::Notifier& notifier, const std::atomic<bool>& stop) {
  const auto deadline = Clock::now() + app::seconds(config.wait_timeout);
  AnnouncedSpec found;
  dds::SampleMeta meta;
  while (!stop.load() && Clock::now() < deadline) {  // woken by an EnvSpec (reader) and Stop()
    while (reader.take(found.spec, &meta))
      if (meta.valid_data && (config.actor_id == 0 || found.spec.actor_id == config.actor_id)) {
        found.publisher = meta.publisher;
        return found;
      }
    notifier.wait_for(app::time_until(deadline));
  }
  return std::nullopt;
}

/// The learner's DDS endpoints, made before the EnvSpec wait so that they match meanwhile;
/// the transition reader joins once the learner is ready (LearnerRun::start).
struct LearnerEndpoints {
  LearnerEndpoints(const dds::ParticipantConfig& config, dds::Notifier& wake, const std::string& task,
                   std::int32_t strength)
      : participant(config),
        notifier(wake),
        spec_reader(participant.env_spec_reader(&wake)),
        eos_reader(participant.end_of_stream_reader(&wake)),
        actor_status_reader(participant.actor_status_reader(nullptr)),
        params_writer(participant.params_writer(task, strength)),
        status_writer(participant.learner_status_writer(task)) {}

  dds::Participant participant;  ///< owned: a learner the actor lost for good starts a new one
  dds::Notifier& notifier;
  std::unique_ptr<dds::Reader<dds::EnvSpecMsg>> spec_reader;
  std::unique_ptr<dds::Reader<dds::EndOfStreamMsg>> eos_reader;
  std::unique_ptr<dds::Reader<dds::ActorStatusMsg>> actor_status_reader;
  std::unique_ptr<dds::Writer<dds::PolicyParamsMsg>> params_writer;
  std::unique_ptr<dds::Writer<dds::LearnerStatusMsg>> status_writer;
  std::unique_ptr<dds::Reader<TransitionBatch>> batch_reader;
};

/// Why a learner's loop ended (the summary's finished_by).
constexpr const char* kStopped = "stopped";
constexpr const char* kEnded = "end_of_stream";
constexpr const char* kEndedIncomplete = "end_of_stream_incomplete";
constexpr const char* kEndOfHistory = "end_of_history";  ///< offline: the recording ends before its EndOfStream

/// One learner at work on the stream of the actor it follows: its endpoints, its Learner, the
/// shared cadence (chorus/cadence.hpp) and the replacement follower (actor_follower.hpp).
class LearnerRun {
 public:
  /// Learns as `served` says from the stream of `first`, over `io` (null: offline, no DDS).
  LearnerRun(const LearnerConfig& config, std::uint64_t learner_id, LearnerEndpoints* io, const AnnouncedSpec& first,
             ServedSpec served);

  /// Resumes from `resumed` (if any) and writes the first checkpoint; returns an exit code
  /// on failure (bad or unwritable checkpoint), none when ready.
  std::optional<int> start(const std::optional<LearnerCheckpoint>& resumed);
  /// How to replace the endpoints (and their participant) when the actor has evidently lost
  /// this learner: returns the new ones, the old ones gone.
  void on_reconnect(std::function<LearnerEndpoints*()> reconnect) { reconnect_ = std::move(reconnect); }
  /// Learns until the stream ends or `stop`; then publishes and writes the outputs. Exit code.
  int run(const std::atomic<bool>& stop);
  /// Learns `history` from where the learner stands (the recorded steps before the live ones).
  void learn_history(dds::RecordedStream& history);
  /// Offline: learns `history` and writes the outputs. Exit code (1: a corrupt recording).
  int run_offline(dds::RecordedStream& history);
  /// Live: the first live batch waits until `history` (already learned) reaches it.
  void join_after(dds::RecordedStream& history) { history_ = &history; }

 private:
  void publish();
  void evaluate(std::uint64_t step);
  void save_checkpoint_now();
  /// How long the loop may sleep: until the next deadline (data and Stop() wake it earlier).
  std::chrono::milliseconds wait_budget() const;
  void take_batches(const std::atomic<bool>& stop);
  void take_spec_updates();
  void take_stream_news();
  /// A new participant when the followed actor has been silent far longer than the lease: see
  /// the definition.
  void rejoin_if_dropped();
  void on_batch(TransitionBatch& batch);
  /// Live with --history: replays the recording until it reaches `live_seq` (the first live
  /// step), re-reading files that are still being written, for at most --history-wait s
  /// without progress; what is still missing then is a counted gap.
  void reach_live(std::uint64_t live_seq, const std::atomic<bool>& stop);
  void report_status();
  dds::LearnerStatusMsg publish_status(bool finished);
  /// finished_by when the stream is over, null while it goes on.
  const char* stream_over() const;
  void finish(const char* finished_by);
  nlohmann::json summary(const char* finished_by) const;

  const LearnerConfig& config_;
  const std::uint64_t learner_id_;
  LearnerEndpoints* io_;
  ServedSpec served_;
  const EnvShape shape_;
  const std::string method_;
  Learner learner_;
  ActorFollower follower_;
  LearnerCadence cadence_;
  std::unique_ptr<CurveWriter> curves_;
  std::uint32_t version_ = 0;
  std::pair<std::uint64_t, std::uint32_t> published_for_;  ///< (actor id, epoch) of the last publication
  double last_metric_ = std::numeric_limits<double>::quiet_NaN();
  double reward_total_ = 0.0;  ///< the task's reward summed over the steps trained by this process
  TransitionBatch batch_;
  BatchProblem batch_problem_ = BatchProblem::kOk;
  std::uint64_t foreign_batches_ = 0;
  std::optional<std::uint64_t> end_total_;
  Clock::time_point end_seen_at_ = Clock::now();
  Clock::time_point last_data_at_ = Clock::now();
  bool stream_data_seen_ = false;  ///< a batch of the followed stream arrived (reset when following another)
  Clock::time_point last_status_at_ = Clock::now();  ///< the followed actor's last ActorStatus
  Clock::time_point last_rejoin_{};  ///< the last rejoin_if_dropped() (none yet: the epoch)
  std::uint64_t rejoins_ = 0;  ///< new participants started by rejoin_if_dropped()
  std::function<LearnerEndpoints*()> reconnect_;
  std::uint64_t actor_steps_ = 0;
  std::string mixed_version_warned_;  ///< the actor version last warned about (versions mix)
  const Clock::time_point run_start_ = Clock::now();
  Clock::time_point status_window_start_ = run_start_;
  std::uint64_t status_window_seq_ = 0;
  app::PeriodicDeadline status_due_;
  app::PeriodicDeadline checkpoint_due_;
  LearnerCounters logged_;
  dds::RecordedStream* history_ = nullptr;  ///< live with --history: until the live stream is reached
  nlohmann::json history_report_;      ///< the summary's "history"
};

CadenceHooks cadence_hooks(Learner& learner, Evaluator& evaluator, const TransitionBatch& batch,
                           const BatchProblem& problem, std::function<void(std::uint64_t)> evaluate,
                           std::function<void()> publish) {
  CadenceHooks hooks;
  hooks.learn = [&learner, &evaluator, &batch, &problem](std::size_t offset, std::size_t count) {
    if (problem != BatchProblem::kOk) return;
    learner.consume_steps(batch, offset, offset + count);
    for (std::size_t i = offset; i < offset + count; ++i)  // a stream estimate's steps (others ignore them)
      evaluator.observe(batch.observation(i), batch.action(i), batch.behavior_prob[i], batch.reward(i));
  };
  hooks.position = [&learner] { return learner.next_seq(); };
  hooks.evaluate = std::move(evaluate);
  hooks.publish = std::move(publish);
  return hooks;
}

LearnerRun::LearnerRun(const LearnerConfig& config, std::uint64_t learner_id, LearnerEndpoints* io,
                       const AnnouncedSpec& first, ServedSpec served)
    : config_(config),
      learner_id_(learner_id),
      io_(io),
      served_(std::move(served)),
      shape_(served_.shape),
      method_(served_.options.mode == LearnerMode::kOnPolicy ? "onpolicy" : first.spec.behavior),
      learner_(*served_.policy, served_.task, shape_.reward_names.size(), served_.options),
      follower_(first.spec, first.publisher, config.actor_id, Clock::now()),
      cadence_(config.eval_every, config.publish_every,
               cadence_hooks(
                   learner_, *served_.evaluator, batch_, batch_problem_, [this](std::uint64_t step) { evaluate(step); },
                   [this] { publish(); })),
      status_due_(config.dds.status_period, run_start_),
      checkpoint_due_(config.checkpoint_every, run_start_ + std::chrono::duration_cast<Clock::duration>(
                                                               std::chrono::duration<double>(config.checkpoint_every))),
      logged_(learner_.counters()) {}

std::optional<int> LearnerRun::start(const std::optional<LearnerCheckpoint>& resumed) {
  // A checkpoint resumes θ, traces, stream position and parameter version; the Learner itself
  // resets the trace when the stream moved on meanwhile (new epoch or a sequence gap).
  if (resumed) {
    try {
      learner_.restore(resumed->state);
    } catch (const InputError& e) {
      spdlog::error("{}: {}", config_.checkpoint, e.what());
      return kExitBadInput;
    }
    version_ = resumed->param_version;
    spdlog::info("resumed from {}: parameter version {}, {} steps trained, next step {}", config_.checkpoint, version_,
                 learner_.counters().steps_trained, learner_.next_seq());
    logged_ = learner_.counters();
  }
  if (!config_.checkpoint.empty()) {
    try {
      save_checkpoint_now();  // now, so an unwritable path fails at start, not after an hour of learning
    } catch (const std::exception& e) {
      spdlog::error("cannot write the checkpoint: {}", e.what());
      return kExitBadInput;
    }
  }
  spdlog::info("learning task {} (channel {}), {}, method {}", config_.task, served_.task,
               served_.options.describe(), method_);
  if (!config_.out.empty()) {
    std::filesystem::create_directories(config_.out);
    curves_ = std::make_unique<CurveWriter>(config_.out + "/curves.csv");
  }
  if (io_) {
    io_->batch_reader = io_->participant.transition_reader(served_.flow, &io_->notifier, &follower_.spec());
    spdlog::info("transition stream: {}", io_->batch_reader->data_sharing()
                                              ? "bounded type, Fast DDS data sharing with an actor on this host"
                                              : "unbounded type, transports only");
  }
  publish();  // now, so the actor's schedule includes this task
  return std::nullopt;
}

void LearnerRun::save_checkpoint_now() {
  save_checkpoint(config_.checkpoint, {config_.task, served_.options.describe(), version_, learner_.state()});
}

void LearnerRun::publish() {
  dds::PolicyParamsMsg msg;
  msg.task = config_.task;
  // Bound to the followed actor's current run: its actor accepts only parameters trained on it.
  msg.actor_id = follower_.spec().actor_id;
  msg.epoch = follower_.spec().epoch;
  published_for_ = {msg.actor_id, msg.epoch};
  msg.version = ++version_;
  msg.learner_id = learner_id_;
  msg.steps_trained = learner_.counters().steps_trained;
  msg.stream_seq = learner_.next_seq();
  msg.publish_every = config_.publish_every;
  msg.ownership_strength = config_.ownership_strength;
  msg.theta = learner_.theta();
  if (io_ && !io_->params_writer->write(msg)) spdlog::warn("could not publish parameters version {}", version_);
}

void LearnerRun::evaluate(std::uint64_t step) {
  last_metric_ = served_.evaluator->evaluate(served_.task, learner_.theta().data());
  if (curves_) {
    curves_->write({method_, 0, step, config_.task, served_.evaluator->metric(), last_metric_});
    curves_->flush();
  }
}

void LearnerRun::on_batch(TransitionBatch& batch) {
  // Validated once; the cadence then has the steps learned in place, stopping at each boundary.
  // A --reward task's channel is computed from the signals first (a batch without them is refused).
  batch_problem_ = served_.reward && !append_reward_channel(batch, *served_.reward) ? BatchProblem::kBadSignals
                                                                                     : learner_.check(batch, shape_);
  if (batch_problem_ != BatchProblem::kOk)
    spdlog::debug("refused batch at step {}: {}", batch.first_seq, to_string(batch_problem_));
  cadence_.feed(StreamId{batch.actor_id, batch.epoch}, batch.first_seq, batch.size());
}

void LearnerRun::take_spec_updates() {
  for (std::uint64_t lost : io_->spec_reader->take_lost_publishers()) follower_.lost(lost);
  dds::EnvSpecMsg newer;
  dds::SampleMeta meta;
  while (io_->spec_reader->take(newer, &meta))
    if (meta.valid_data) follower_.offer(newer, meta.publisher);
  if (follower_.maybe_switch(Clock::now())) {
    end_total_.reset();
    stream_data_seen_ = false;
  }
  // A restarted or replacing actor refuses θ bound to the old run: publish for the new one now.
  const dds::EnvSpecMsg& spec = follower_.spec();
  if (published_for_.first != spec.actor_id || published_for_.second != spec.epoch) publish();
}

void LearnerRun::take_batches(const std::atomic<bool>& stop) {
  dds::SampleMeta meta;
  while (!stop.load() && io_->batch_reader->take(batch_, &meta)) {
    if (!meta.valid_data) continue;
    if (batch_.actor_id != follower_.spec().actor_id) {
      ++foreign_batches_;
      continue;
    }
    last_data_at_ = Clock::now();
    stream_data_seen_ = true;
    follower_.heard(last_data_at_);
    if (history_) {
      TransitionBatch live;
      std::swap(live, batch_);  // the replay decodes into batch_
      reach_live(live.first_seq, stop);
      std::swap(live, batch_);
    }
    on_batch(batch_);
  }
}

void LearnerRun::take_stream_news() {
  dds::SampleMeta meta;
  dds::EndOfStreamMsg eos;
  const dds::EnvSpecMsg& spec = follower_.spec();
  while (io_->eos_reader->take(eos, &meta))
    if (meta.valid_data && eos.actor_id == spec.actor_id && eos.epoch == spec.epoch && !end_total_) {
      end_total_ = eos.total_steps;
      end_seen_at_ = Clock::now();
      spdlog::info("actor announced the end of its stream at {} steps", eos.total_steps);
    }
  dds::ActorStatusMsg actor_status;
  while (io_->actor_status_reader->take(actor_status, &meta))
    if (meta.valid_data && actor_status.actor_id == spec.actor_id) {
      actor_steps_ = actor_status.steps;
      last_status_at_ = Clock::now();
      follower_.heard(last_status_at_);
      if (actor_status.version != version_id() && actor_status.version != mixed_version_warned_) {
        spdlog::warn("the actor runs chorus {}, this learner {}: versions mix on this domain", actor_status.version,
                     version_id());
        mixed_version_warned_ = actor_status.version;
      }
    }
}

// Discovery can end up one-sided: the discovery server (or the actor) dropped this learner at
// its lease (a stop of about the lease, a loss burst), while this side never saw them go, so
// nothing is re-announced and no step comes again (tools/chaos: twice in 231 faults). A new
// status writer did not help; a new participant has a new GUID prefix, which every peer
// discovers afresh. Judged by silence: no batch and no ActorStatus for kSilentSeconds.
void LearnerRun::rejoin_if_dropped() {
  constexpr double kSilentSeconds = 12.0;  // three participant leases (4 s in deploy/qos)
  constexpr double kRetrySeconds = 20.0;
  if (!io_ || !reconnect_ || end_total_ || learner_.counters().transitions_seen == 0) return;
  const double silent = seconds_since(std::max(last_data_at_, last_status_at_));
  if (silent < kSilentSeconds || seconds_since(last_rejoin_) < kRetrySeconds) return;
  spdlog::warn("nothing from actor {:016x} for {:.1f} s (at step {}): joining again with a new participant, in case "
               "it dropped this learner",
               follower_.spec().actor_id, silent, learner_.next_seq());
  io_ = reconnect_();
  io_->batch_reader = io_->participant.transition_reader(served_.flow, &io_->notifier, &follower_.spec());
  last_rejoin_ = Clock::now();
  ++rejoins_;
  publish();
}

dds::LearnerStatusMsg LearnerRun::publish_status(bool finished) {
  WeightWindow window = learner_.take_window();
  reward_total_ += window.sum_reward;
  const LearnerCounters& c = learner_.counters();
  const double elapsed = seconds_since(status_window_start_);
  dds::LearnerStatusMsg status;
  status.task = config_.task;
  status.learner_id = learner_id_;
  status.mode = to_string(served_.options.mode);
  status.variant = served_.options.describe();
  status.actor_id = follower_.spec().actor_id;
  status.epoch = cadence_.started() ? cadence_.stream().epoch : follower_.spec().epoch;
  status.next_seq = learner_.next_seq();
  status.lag_steps = actor_steps_ > learner_.next_seq() ? actor_steps_ - learner_.next_seq() : 0;
  status.steps_per_second = elapsed > 0 ? static_cast<double>(c.transitions_seen - status_window_seq_) / elapsed : 0;
  status.transitions_seen = c.transitions_seen;
  status.steps_trained = c.steps_trained;
  status.trace_resets = c.trace_resets;
  status.gaps = c.gaps;
  status.steps_missed = c.steps_missed;
  status.bad_batches = c.bad_batches;
  status.mean_rho = window.mean_rho();
  status.max_rho = window.max_rho;
  status.effective_sample_size = window.effective_sample_size();
  status.avg_reward = window.mean_reward();
  status.params_version = version_;
  status.metric = served_.evaluator->metric();
  status.metric_value = last_metric_;
  status.finished = finished;
  status.version = version_id();
  if (io_) io_->status_writer->write(status);
  status_window_start_ = Clock::now();
  status_window_seq_ = c.transitions_seen;
  return status;
}

void LearnerRun::report_status() {
  const dds::LearnerStatusMsg status = publish_status(false);
  const LearnerCounters& c = learner_.counters();
  spdlog::info("step {} {:.0f} steps/s {} {:.4g} rho mean {:.3g} max {:.3g} ess {:.0f} resets {} gaps {} v{}",
               status.next_seq, status.steps_per_second, status.metric, last_metric_, status.mean_rho, status.max_rho,
               status.effective_sample_size, c.trace_resets, c.gaps, version_);
  if (c.gaps > logged_.gaps)
    spdlog::warn("{} sequence gaps ({} steps missed) since the last report; trace reset", c.gaps - logged_.gaps,
                 c.steps_missed - logged_.steps_missed);
  if (c.bad_batches > logged_.bad_batches)
    spdlog::warn("{} malformed batches refused since the last report", c.bad_batches - logged_.bad_batches);
  logged_ = c;
}

void LearnerRun::learn_history(dds::RecordedStream& history) {
  history.set_decode_signals(served_.reward.has_value());  // only a --reward task reads them
  const dds::HistoryReport report = history.replay(learner_.next_seq(), batch_, [this](const TransitionBatch&) {
    on_batch(batch_);  // the replay decodes into batch_ and hands it out
    if (status_due_.due(Clock::now())) report_status();
  });
  if (history_report_.is_null()) history_report_ = {{"files", report.files}, {"replays", 0}, {"batches", 0}};
  history_report_["replays"] = history_report_["replays"].get<std::uint64_t>() + 1;
  history_report_["batches"] = history_report_["batches"].get<std::uint64_t>() + report.batches;
  history_report_["other_batches"] = report.other_batches;
  history_report_["skipped_batches"] = report.skipped_batches;  // of the last read: already learned, not decoded
  history_report_["next_seq"] = learner_.next_seq();
  history_report_["truncations"] = report.truncations;
  const bool first = history_report_["replays"].get<std::uint64_t>() == 1;
  spdlog::log(first ? spdlog::level::info : spdlog::level::debug, "history: {} batches from {} file(s), next step {}{}",
              report.batches, report.files, learner_.next_seq(),
              report.truncations.empty() ? "" : " (a file ends early: " + report.truncations.back() + ")");
}

void LearnerRun::reach_live(std::uint64_t live_seq, const std::atomic<bool>& stop) {
  auto progress_at = Clock::now();
  while (!stop.load() && learner_.next_seq() < live_seq && seconds_since(progress_at) < config_.history_wait) {
    const std::uint64_t before = learner_.next_seq();
    learn_history(*history_);  // the recorder closes a chunk at least every --flush-every s
    if (learner_.next_seq() > before) progress_at = Clock::now();
    const Clock::time_point retry_at = Clock::now() + std::chrono::milliseconds(100);
    while (learner_.next_seq() < live_seq && !stop.load() && Clock::now() < retry_at)
      io_->notifier.wait_for(std::chrono::duration_cast<std::chrono::milliseconds>(retry_at - Clock::now()));
  }
  if (learner_.next_seq() < live_seq)
    spdlog::warn("the recording ends at step {}, the live stream starts at {}: a gap", learner_.next_seq(), live_seq);
  else
    spdlog::info("history reached the live stream (first live step {}, next step {}, {} reads of the recording)",
                 live_seq, learner_.next_seq(), history_report_["replays"].get<std::uint64_t>());
  history_report_["live_from"] = live_seq;
  history_ = nullptr;
}

int LearnerRun::run_offline(dds::RecordedStream& history) {
  int code = 0;
  try {
    learn_history(history);
  } catch (const mcap::McapError& e) {
    spdlog::error("{} (learned up to step {})", e.what(), learner_.next_seq());
    code = 1;
  } catch (const InputError& e) {
    spdlog::error("{} (learned up to step {})", e.what(), learner_.next_seq());
    code = kExitBadInput;
  }
  end_total_ = history.end_total();
  finish(end_total_ && learner_.next_seq() >= *end_total_ ? kEnded : kEndOfHistory);
  return code;
}

const char* LearnerRun::stream_over() const {
  if (!end_total_) return nullptr;
  const bool complete = learner_.next_seq() >= *end_total_;
  const auto quiet_since = std::max(end_seen_at_, last_data_at_);
  const bool quiet = seconds_since(quiet_since) >= config_.end_grace;
  if (complete || (quiet && served_.flow == dds::FlowMode::kRealtime) || *end_total_ == 0)
    return complete ? kEnded : kEndedIncomplete;
  // Lossless owes a learner only the steps written after it matched: none arrived, none are owed.
  if (quiet && !stream_data_seen_) {
    spdlog::warn("the actor ended its stream at {} before sending this learner a step (it has {}): it joined too late",
                 *end_total_, learner_.next_seq());
    return kEndedIncomplete;
  }
  if (quiet && served_.flow == dds::FlowMode::kLossless && seconds_since(quiet_since) > 30.0) {
    spdlog::warn("lossless stream ended at {} but only {} steps arrived", *end_total_, learner_.next_seq());
    return kEndedIncomplete;
  }
  return nullptr;
}

std::chrono::milliseconds LearnerRun::wait_budget() const {
  const Clock::time_point now = Clock::now();
  Clock::time_point until = status_due_.next();
  if (!config_.checkpoint.empty()) until = std::min(until, checkpoint_due_.next());
  // The end-grace and silent-actor rules are judged by the clock alone: look again soon.
  if (end_total_ || follower_.candidate()) until = std::min(until, now + std::chrono::milliseconds(100));
  return std::chrono::duration_cast<std::chrono::milliseconds>(std::max(until - now, Clock::duration::zero()));
}

int LearnerRun::run(const std::atomic<bool>& stop) {
  const char* finished_by = kStopped;
  while (!stop.load()) {
    io_->notifier.wait_for(wait_budget());
    take_spec_updates();
    take_batches(stop);
    take_stream_news();
    rejoin_if_dropped();
    if (!config_.checkpoint.empty() && checkpoint_due_.due(Clock::now())) {
      try {
        save_checkpoint_now();
      } catch (const std::exception& e) {
        spdlog::warn("checkpoint failed (learning goes on): {}", e.what());
      }
    }
    if (status_due_.due(Clock::now())) report_status();
    if (const char* over = stream_over()) {
      finished_by = over;
      break;
    }
  }
  finish(finished_by);
  return 0;
}

nlohmann::json LearnerRun::summary(const char* finished_by) const {
  const dds::EnvSpecMsg& spec = follower_.spec();
  const StreamId stream = cadence_.started() ? cadence_.stream() : StreamId{spec.actor_id, spec.epoch};
  nlohmann::json j;
  j["chorus_version"] = version_json();
  j["task"] = config_.task;
  j["task_index"] = served_.task;
  j["reward"] = config_.reward.empty() ? nlohmann::json(nullptr) : nlohmann::json(config_.reward);
  j["learner_id"] = learner_id_;
  j["actor_id"] = stream.actor_id;
  j["epoch"] = stream.epoch;
  j["env"] = shape_.name;
  j["method"] = method_;
  j["behavior"] = spec.behavior;
  j["flow"] = spec.flow;
  j["seed"] = spec.seed;
  j["variant"] = served_.options.describe();
  j["preset"] = served_.options.preset;
  j["learner_settings"] = settings_json(served_.options);
  j["gamma"] = served_.options.gamma;
  j["alpha"] = served_.options.alpha;
  j["finished_by"] = finished_by;
  j["steps"] = learner_.next_seq();
  j["end_of_stream_steps"] = end_total_ ? nlohmann::json(*end_total_) : nlohmann::json(nullptr);
  j["seconds"] = seconds_since(run_start_);
  j["version"] = version_;
  j["metric"] = served_.evaluator->metric();
  j["final_metric"] = std::isfinite(last_metric_) ? nlohmann::json(last_metric_) : nlohmann::json(nullptr);
  j["counters"] = learner_.counters();  // chorus/json_io.hpp
  j["reward_total"] = reward_total_;
  j["foreign_batches"] = foreign_batches_;
  j["rejoins"] = rejoins_;
  j["history"] = history_report_;
  j["theta"] = learner_.theta();
  return j;
}

void LearnerRun::finish(const char* finished_by) {
  cadence_.finish();  // the final evaluation, unless the last one was at the last step
  publish();
  publish_status(true);
  if (!config_.checkpoint.empty()) {
    try {
      save_checkpoint_now();
    } catch (const std::exception& e) {
      spdlog::error("final checkpoint failed: {}", e.what());
    }
  }
  if (io_ && !io_->params_writer->wait_for_acknowledgments(std::chrono::seconds(2)))
    spdlog::debug("final parameters not acknowledged by every reader");
  const LearnerCounters& c = learner_.counters();
  spdlog::info("{}: {} steps seen, {} trained, {} resets, {} gaps ({} steps missed), {} bad batches, {} {:.6g}",
               finished_by, c.transitions_seen, c.steps_trained, c.trace_resets, c.gaps, c.steps_missed, c.bad_batches,
               served_.evaluator->metric(), last_metric_);
  if (config_.out.empty()) return;
  const std::string path = config_.out + "/final_params.json";
  std::ofstream(path) << summary(finished_by).dump(2) << '\n';
  spdlog::info("wrote {} and {}/curves.csv", path, config_.out);
}

/// Offline: learns the recording named by --history without joining a domain. Exit code.
int learn_offline(const LearnerConfig& config, std::uint64_t learner_id,
                  const std::optional<LearnerCheckpoint>& resumed) {
  std::optional<dds::RecordedStream> history;
  std::optional<ServedSpec> served;
  try {
    history.emplace(dds::expand_recording_paths(config.history, "--history"));
    served = serve(config, history->spec());
  } catch (const mcap::McapError& e) {
    spdlog::error("{}", e.what());
    return 1;
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  const dds::EnvSpecMsg& spec = history->spec();
  spdlog::info("offline: learning the recording of actor {:016x} epoch {}: {} with tasks [{}], behavior {}",
               spec.actor_id, spec.epoch, spec.shape.name, join(spec.shape.reward_names), spec.behavior);
  LearnerRun run(config, learner_id, nullptr, AnnouncedSpec{spec, 0}, std::move(*served));
  if (const std::optional<int> failed = run.start(resumed)) return *failed;
  return run.run_offline(*history);
}

/// The recording named by --history, checked to be the stream of the live actor `live`;
/// throws InputError (another environment or stream) or mcap::McapError.
dds::RecordedStream open_history(const LearnerConfig& config, const dds::EnvSpecMsg& live) {
  dds::RecordedStream history(dds::expand_recording_paths(config.history, "--history"));
  const dds::EnvSpecMsg& recorded = history.spec();
  if (recorded.shape.name != live.shape.name || recorded.config_text != live.config_text)
    throw InputError("--history: a recording of another environment (" + recorded.shape.name +
                     ") than the live actor's (" + live.shape.name + ")");
  if (recorded.actor_id != live.actor_id || recorded.epoch != live.epoch)
    throw InputError("--history: a recording of actor " + std::to_string(recorded.actor_id) + " epoch " +
                     std::to_string(recorded.epoch) + ", not of the live actor " + std::to_string(live.actor_id) +
                     " epoch " + std::to_string(live.epoch));
  return history;
}

}  // namespace

LearnerService::LearnerService(LearnerConfig config) : config_(std::move(config)) { config_.validate(); }

int LearnerService::Run() {
  const std::uint64_t learner_id = app::derive_process_id();
  spdlog::info("learner {:016x} config {}", learner_id, config_.to_json());
  std::optional<LearnerCheckpoint> resumed;
  try {
    resumed = read_checkpoint(config_);
  } catch (const InputError& e) {
    spdlog::error("{}", e.what());
    return kExitBadInput;
  }
  if (config_.offline) return learn_offline(config_, learner_id, resumed);
  dds::ParticipantConfig participant_config;
  participant_config.domain = config_.dds.domain;
  participant_config.profiles_file = config_.dds.profiles;
  participant_config.name = "chorus-learner-" + config_.task;
  participant_config.system = config_.dds.system;
  participant_config.data_sharing = config_.dds.data_sharing_allowed();
  auto io = std::make_unique<LearnerEndpoints>(participant_config, notifier_, config_.task, config_.ownership_strength);

  const std::optional<AnnouncedSpec> first = wait_for_spec(config_, *io->spec_reader, notifier_, stop_);
  if (!first) {
    if (stop_.load()) return 0;
    spdlog::error("no actor on domain {} within --wait-timeout {} s (is chorus-actor running with --domain {}?)",
                  config_.dds.domain, config_.wait_timeout, config_.dds.domain);
    return kExitNoActor;
  }
  const dds::EnvSpecMsg& spec = first->spec;
  spdlog::info("following actor {:016x} epoch {}: {} with tasks [{}], behavior {}, flow {}, seed {}", spec.actor_id,
               spec.epoch, spec.shape.name, join(spec.shape.reward_names), spec.behavior, spec.flow, spec.seed);
  std::optional<ServedSpec> served;
  std::optional<dds::RecordedStream> history;
  try {
    served = serve(config_, spec);
    if (!config_.history.empty()) history.emplace(open_history(config_, spec));
  } catch (const std::exception& e) {  // InputError, mcap::McapError
    spdlog::error("cannot serve the EnvSpec of actor {:016x}: {}", spec.actor_id, e.what());
    return kExitBadInput;
  }
  LearnerRun run(config_, learner_id, io.get(), *first, std::move(*served));
  run.on_reconnect([&] {
    io.reset();  // the old participant leaves (the actor may still list it)
    io = std::make_unique<LearnerEndpoints>(participant_config, notifier_, config_.task, config_.ownership_strength);
    return io.get();
  });
  if (const std::optional<int> failed = run.start(resumed)) return *failed;
  if (history) {
    run.learn_history(*history);
    run.join_after(*history);
  }
  return run.run(stop_);
}

}  // namespace chorus
