#include "task_learner.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "chorus/app/support.hpp"
#include "chorus/app/timing.hpp"
#include "chorus/json_io.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/random.hpp"
#include "chorus/version.hpp"

namespace chorus {
namespace {

using app::Clock;
using app::join;
using app::seconds_since;

/// Task `task`'s --reward expression (`expression`) over the stream's signals; throws
/// InputError when the task name is one of the stream's channels, the stream has no signals or
/// the expression does not parse.
RewardExpression reward_of(const std::string& task, const std::string& expression, const EnvShape& shape) {
  if (shape.task_index(task) >= 0)
    throw InputError("--task " + task + " is one of the stream's reward channels; a --reward task needs a new name");
  if (shape.signal_names.empty())
    throw InputError("--reward: the stream carries no raw signals (an actor or recording of a build before them); "
                     "a task the actor never had cannot be learned from it");
  return RewardExpression(expression, shape.signal_names);
}

/// Streams a fleet's learner keeps at most (a member's stream is dropped at its lease before that).
constexpr std::size_t kMaxFleetStreams = 64;

/// Where a learner's cadence stands: the followed actor's step count, or in a fleet the steps
/// received from every actor (counters().transitions_seen, which a checkpoint keeps).
std::uint64_t cadence_position(const Learner& learner, bool fleet) {
  return fleet ? learner.counters().transitions_seen : learner.next_seq();
}

CadenceHooks cadence_hooks(FleetLearner& fleet, Evaluator& evaluator, const TransitionBatch& batch,
                           const BatchProblem& problem, bool in_fleet, std::function<void(std::uint64_t)> evaluate,
                           std::function<void()> publish) {
  CadenceHooks hooks;
  hooks.learn = [&fleet, &evaluator, &batch, &problem](std::size_t offset, std::size_t count) {
    if (problem != BatchProblem::kOk) return;
    fleet.consume_steps(batch, offset, offset + count);
    if (!evaluator.observes_stream()) return;
    for (std::size_t i = offset; i < offset + count; ++i)  // a stream estimate's steps
      evaluator.observe(batch.observation(i), batch.action(i), batch.behavior_prob[i], batch.reward(i));
  };
  hooks.position = [&fleet, in_fleet] { return cadence_position(fleet.learner(), in_fleet); };
  hooks.evaluate = std::move(evaluate);
  hooks.publish = std::move(publish);
  return hooks;
}

}  // namespace

ServedSpec serve(const LearnerConfig& config, const std::string& task, const dds::EnvSpecMsg& spec) {
  const EnvShape& shape = spec.shape;
  ServedSpec served;
  served.shape = shape;
  // The process's --reward tasks add their channels after the stream's, in the order of the
  // tasks (TaskFeed::on_batch computes them in that order), so every task sees that shape.
  const std::map<std::string, std::string> expressions = config.reward_expressions();
  if (!expressions.empty())
    for (const std::string& name : config.tasks())
      if (expressions.count(name)) served.shape.reward_names.push_back(name);
  const int task_index = shape.task_index(task);
  const auto expression = expressions.find(task);
  if (expression != expressions.end()) {
    served.reward = reward_of(task, expression->second, shape);
    served.task = static_cast<std::size_t>(served.shape.task_index(task));
  } else if (task_index < 0) {
    throw InputError("task '" + task + "' is not one of its reward channels (expected one of: " +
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
                                                           reward_of(task, expression->second, shape))
                                   : make_evaluator(shape.name, spec.config_text, *served.policy, eval);
  served.flow = dds::parse_flow_mode(spec.flow);
  // A --task-setting (or a preset value) naming a task applies to that task's learner only; each
  // task it names must be one of the served shape's.
  const std::string scope = preset_scope(shape.name, spec.config_text);  // the crawler's: with its features
  config.learner.check_tasks(scope, served.shape.reward_names);
  served.options = config.learner.resolve(scope, task);
  if (!config.gamma_given) served.options.gamma = spec.gamma;
  served.options.mode = parse_learner_mode(config.mode);
  served.options.validate();
  return served;
}

TaskLearner::TaskLearner(const LearnerConfig& config, TaskFiles files, std::uint64_t learner_id,
                         const SharedStream& shared, ServedSpec served, const TransitionBatch& batch,
                         const BatchProblem& problem, TaskWriters* writers, bool tagged)
    : config_(config),
      files_(std::move(files)),
      learner_id_(learner_id),
      shared_(shared),
      served_(std::move(served)),
      shape_(served_.shape),
      method_(served_.options.mode == LearnerMode::kOnPolicy ? "onpolicy" : shared.follower.spec().behavior),
      tagged_(tagged),
      fleet_(*served_.policy, served_.task, shape_.reward_names.size(), served_.options,
             shared.fleet ? kMaxFleetStreams : 1),
      learner_(fleet_.learner()),
      cadence_(config.eval_every, config.publish_every,
               cadence_hooks(
                   fleet_, *served_.evaluator, batch, problem, shared.fleet.has_value(),
                   [this](std::uint64_t step) { evaluate(step); }, [this] { publish(); })),
      writers_(writers),
      logged_(learner_.counters()) {}

std::optional<int> TaskLearner::start(const std::optional<LearnerCheckpoint>& resumed) {
  // A checkpoint resumes θ, traces, stream position and parameter version; the Learner itself
  // resets the trace when the stream moved on meanwhile (new epoch or a sequence gap).
  if (resumed) {
    try {
      learner_.restore(resumed->state);
    } catch (const InputError& e) {
      spdlog::error("{}: {}", files_.checkpoint, e.what());
      return kExitBadInput;
    }
    version_ = resumed->param_version;
    spdlog::info("resumed from {}: parameter version {}, {} steps trained, next step {}", files_.checkpoint, version_,
                 learner_.counters().steps_trained, learner_.next_seq());
    logged_ = learner_.counters();
  }
  if (!files_.checkpoint.empty()) {
    try {
      save_checkpoint_now();  // now, so an unwritable path fails at start, not after an hour of learning
    } catch (const std::exception& e) {
      spdlog::error("cannot write the checkpoint: {}", e.what());
      return kExitBadInput;
    }
  }
  spdlog::info("learning task {} (channel {}), {}, method {}", files_.task, served_.task, served_.options.describe(),
               method_);
  if (!files_.out.empty()) {
    std::filesystem::create_directories(files_.out);
    curves_ = std::make_unique<CurveWriter>(files_.out + "/curves.csv");
  }
  return std::nullopt;
}

void TaskLearner::save_checkpoint_now() {
  save_checkpoint(files_.checkpoint, {files_.task, served_.options.describe(), version_, learner_.state()});
}

void TaskLearner::save_checkpoint_logged(bool final) {
  if (files_.checkpoint.empty()) return;
  try {
    save_checkpoint_now();
  } catch (const std::exception& e) {
    if (final) spdlog::error("{}final checkpoint failed: {}", tag(), e.what());
    else spdlog::warn("{}checkpoint failed (learning goes on): {}", tag(), e.what());
  }
}

void TaskLearner::feed(StreamId stream, std::uint64_t first_seq, std::size_t size) {
  if (shared_.fleet) cadence_.feed(StreamId{}, cadence_position(learner_, true), size);
  else cadence_.feed(stream, first_seq, size);
}

void TaskLearner::publish() {
  ++version_;
  if (!shared_.fleet) {
    publish_for(shared_.follower.spec().actor_id, shared_.follower.spec().epoch, learner_.next_seq());
    return;
  }
  for (const auto& [actor_id, member] : shared_.fleet->members())
    if (!member.writer_lost) publish_for(actor_id, member.epoch, fleet_.next_seq_of(actor_id).value_or(0));
}

void TaskLearner::publish_for(std::uint64_t actor_id, std::uint32_t epoch, std::uint64_t stream_seq) {
  dds::PolicyParamsMsg msg;
  msg.task = files_.task;
  // Bound to the actor's current run: an actor accepts only parameters trained on its run. In a
  // fleet every member's run is trained on, and each gets its own sample (its own instance).
  msg.actor_id = actor_id;
  msg.epoch = epoch;
  published_for_[actor_id] = epoch;
  msg.version = version_;
  msg.learner_id = learner_id_;
  msg.steps_trained = learner_.counters().steps_trained;
  msg.stream_seq = stream_seq;
  msg.publish_every = config_.publish_every;
  msg.ownership_strength = config_.ownership_strength;
  msg.theta = learner_.theta();
  if (writers_ && !writers_->params->write(msg))
    spdlog::warn("{}could not publish parameters version {}", tag(), version_);
}

void TaskLearner::publish_if_stale() {
  // A restarted, replacing or joining actor refuses θ bound to another run: publish for it now.
  auto stale = [this](std::uint64_t actor_id, std::uint32_t epoch) {
    const auto found = published_for_.find(actor_id);
    return found == published_for_.end() || found->second != epoch;
  };
  if (!shared_.fleet) {
    const dds::EnvSpecMsg& spec = shared_.follower.spec();
    if (stale(spec.actor_id, spec.epoch)) {
      published_for_.clear();
      publish();
    }
    return;
  }
  bool any = false;
  for (const auto& [actor_id, member] : shared_.fleet->members())
    any |= !member.writer_lost && stale(actor_id, member.epoch);
  if (any) publish();
}

void TaskLearner::evaluate(std::uint64_t step) {
  last_metric_ = served_.evaluator->evaluate(served_.task, learner_.theta().data());
  if (curves_) {
    curves_->write({method_, 0, step, files_.task, served_.evaluator->metric(), last_metric_});
    curves_->flush();
  }
}

dds::LearnerStatusMsg TaskLearner::publish_status(bool finished) {
  WeightWindow window = learner_.take_window();
  reward_total_ += window.sum_reward;
  const LearnerCounters& c = learner_.counters();
  const double elapsed = seconds_since(status_window_start_);
  const dds::EnvSpecMsg& spec = shared_.follower.spec();
  dds::LearnerStatusMsg status;
  status.task = files_.task;
  status.learner_id = learner_id_;
  status.mode = to_string(served_.options.mode);
  status.variant = served_.options.describe();
  status.actor_id = spec.actor_id;
  status.epoch = cadence_.started() ? cadence_.stream().epoch : spec.epoch;
  status.next_seq = learner_.next_seq();
  status.lag_steps = shared_.actor_steps > learner_.next_seq() ? shared_.actor_steps - learner_.next_seq() : 0;
  fill_streams(status);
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
  if (writers_) writers_->status->write(status);
  status_window_start_ = Clock::now();
  status_window_seq_ = c.transitions_seen;
  return status;
}

void TaskLearner::fill_streams(dds::LearnerStatusMsg& status) const {
  if (!shared_.fleet) return;
  status.next_seq = cadence_position(learner_, true);  // the curves' step column: steps of every actor
  status.lag_steps = 0;
  for (const StreamInfo& s : fleet_.streams()) {
    status.stream_actors.push_back(s.id.actor_id);
    status.stream_transitions.push_back(s.counters.transitions_seen);
    const auto member = shared_.fleet->members().find(s.id.actor_id);
    if (member != shared_.fleet->members().end() && member->second.status_steps > s.next_seq)
      status.lag_steps += member->second.status_steps - s.next_seq;
  }
}

void TaskLearner::report_status() {
  const dds::LearnerStatusMsg status = publish_status(false);
  const LearnerCounters& c = learner_.counters();
  spdlog::info("{}step {} {:.0f} steps/s {} {:.4g} rho mean {:.3g} max {:.3g} ess {:.0f} resets {} gaps {} v{}", tag(),
               status.next_seq, status.steps_per_second, status.metric, last_metric_, status.mean_rho, status.max_rho,
               status.effective_sample_size, c.trace_resets, c.gaps, version_);
  if (c.gaps > logged_.gaps)
    spdlog::warn("{}{} sequence gaps ({} steps missed) since the last report; trace reset", tag(),
                 c.gaps - logged_.gaps, c.steps_missed - logged_.steps_missed);
  if (c.bad_batches > logged_.bad_batches)
    spdlog::warn("{}{} malformed batches refused since the last report", tag(), c.bad_batches - logged_.bad_batches);
  logged_ = c;
}

nlohmann::json TaskLearner::summary(const char* finished_by) const {
  const dds::EnvSpecMsg& spec = shared_.follower.spec();
  const StreamId stream = cadence_.started() ? cadence_.stream() : StreamId{spec.actor_id, spec.epoch};
  nlohmann::json j;
  j["chorus_version"] = version_json();
  j["task"] = files_.task;
  j["task_index"] = served_.task;
  j["reward"] = served_.reward ? nlohmann::json(served_.reward->text()) : nlohmann::json(nullptr);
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
  j["steps"] = cadence_position(learner_, shared_.fleet.has_value());
  j["end_of_stream_steps"] = shared_.end_total ? nlohmann::json(*shared_.end_total) : nlohmann::json(nullptr);
  j["seconds"] = seconds_since(shared_.run_start);
  j["version"] = version_;
  j["metric"] = served_.evaluator->metric();
  j["final_metric"] = std::isfinite(last_metric_) ? nlohmann::json(last_metric_) : nlohmann::json(nullptr);
  j["counters"] = learner_.counters();  // chorus/json_io.hpp
  j["reward_total"] = reward_total_;
  j["foreign_batches"] = shared_.foreign_batches;
  j["rejoins"] = shared_.rejoins;
  j["history"] = shared_.history_report;
  j["theta"] = learner_.theta();
  if (shared_.fleet) {
    nlohmann::json streams = nlohmann::json::array();
    for (const StreamInfo& info : fleet_.streams())
      streams.push_back({{"actor_id", info.id.actor_id}, {"epoch", info.id.epoch}, {"next_seq", info.next_seq},
                         {"counters", info.counters}});
    j["fleet"] = {{"system", config_.dds.system}, {"streams", streams},
                  {"departures", shared_.fleet->departures()}, {"evictions", fleet_.evictions()}};
  }
  return j;
}

void TaskLearner::finish_stream() {
  cadence_.finish();  // the final evaluation, unless the last one was at the last step
  publish();
  publish_status(true);
  save_checkpoint_logged(true);
}

void TaskLearner::wait_acknowledged(Clock::time_point deadline) {
  const auto left = std::max(deadline - Clock::now(), Clock::duration::zero());
  if (writers_ &&
      !writers_->params->wait_for_acknowledgments(std::chrono::duration_cast<std::chrono::milliseconds>(left)))
    spdlog::debug("{}final parameters not acknowledged by every reader", tag());
}

void TaskLearner::write_outputs(const char* finished_by) {
  const LearnerCounters& c = learner_.counters();
  spdlog::info("{}{}: {} steps seen, {} trained, {} resets, {} gaps ({} steps missed), {} bad batches, {} {:.6g}",
               tag(), finished_by, c.transitions_seen, c.steps_trained, c.trace_resets, c.gaps, c.steps_missed,
               c.bad_batches, served_.evaluator->metric(), last_metric_);
  if (files_.out.empty()) return;
  const std::string path = files_.out + "/final_params.json";
  std::ofstream(path) << summary(finished_by).dump(2) << '\n';
  spdlog::info("wrote {} and {}/curves.csv", path, files_.out);
}

BatchProblem TaskFeed::prepare() {
  // Validated once for every task; each cadence then has the steps learned in place, stopping at
  // each boundary. The --reward tasks' channels are computed from the signals first, in the
  // order of the tasks, which is their order in every task's shape (serve); a batch without
  // the signals is refused.
  const ServedSpec& first = tasks_.front()->served();
  bool signals_ok = true;
  for (const auto& task : tasks_)
    if (signals_ok && task->served().reward) signals_ok = append_reward_channel(batch_, *task->served().reward);
  const BatchProblem problem = signals_ok ? validate_batch(batch_, first.shape) : BatchProblem::kBadSignals;
  if (problem == BatchProblem::kOk) return problem;
  if (signals_ok)
    for (const auto& task : tasks_) task->learner().count_refused();
  spdlog::debug("refused batch at step {}: {}", batch_.first_seq, to_string(problem));
  return problem;
}

void TaskFeed::feed(TaskLearner& task) {
  task.feed(StreamId{batch_.actor_id, batch_.epoch}, batch_.first_seq, batch_.size());
}

void TaskFeed::on_batch() {
  problem_ = prepare();
  for (const auto& task : tasks_) feed(*task);
}

void TaskFeed::on_batches(std::vector<TransitionBatch>& group, std::size_t count) {
  group_problems_.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    std::swap(batch_, group[i]);
    group_problems_[i] = prepare();
    std::swap(batch_, group[i]);
  }
  for (const auto& task : tasks_)
    for (std::size_t i = 0; i < count; ++i) {
      std::swap(batch_, group[i]);
      problem_ = group_problems_[i];
      feed(*task);
      std::swap(batch_, group[i]);
    }
}

std::uint64_t TaskFeed::next_seq() const {
  std::uint64_t lowest = std::numeric_limits<std::uint64_t>::max();
  for (const auto& task : tasks_) lowest = std::min(lowest, task->learner().next_seq());
  return tasks_.empty() ? 0 : lowest;
}

}  // namespace chorus
