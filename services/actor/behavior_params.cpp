#include "behavior_params.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace chorus {

std::string check_params(const dds::PolicyParamsMsg& msg, std::size_t num_params, bool known,
                         std::uint64_t current_learner, std::uint32_t current_version) {
  if (msg.theta.size() != num_params)
    return "theta has " + std::to_string(msg.theta.size()) + " values, expected " + std::to_string(num_params);
  for (double v : msg.theta)
    if (!std::isfinite(v)) return "theta has a non-finite value";
  if (known && msg.learner_id == current_learner && msg.version <= current_version)
    return "stale version " + std::to_string(msg.version) + " (have " + std::to_string(current_version) + ")";
  return {};
}

BehaviorParams::BehaviorParams(const EnvShape& shape, std::size_t num_params, BehaviorActor& actor,
                               double handover_seconds)
    : names_(shape.reward_names),
      num_params_(num_params),
      actor_(actor),
      tasks_(shape.reward_names.size()),
      handover_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(handover_seconds))) {
  for (TaskParams& p : tasks_) p.theta.assign(num_params, 0.0);
}

int BehaviorParams::task_index(const std::string& task) const {
  const auto found = std::find(names_.begin(), names_.end(), task);
  return found == names_.end() ? -1 : static_cast<int>(found - names_.begin());
}

std::string BehaviorParams::task_name(std::int32_t task) const {
  return task == kInitialPolicy ? "initial" : names_.at(static_cast<std::size_t>(task));
}

void BehaviorParams::poll(dds::Reader<dds::PolicyParamsMsg>& reader) {
  dds::PolicyParamsMsg msg;
  dds::SampleMeta meta;
  while (reader.take(msg, &meta)) receive(msg, meta);
  const Clock::time_point now = Clock::now();
  auto standby_matched = [&reader](const std::string& task) { return reader.matched(task) > 0; };
  for (std::uint64_t publisher : reader.take_lost_publishers()) lost(publisher, now, standby_matched);
  expire(now);
}

bool BehaviorParams::receive(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta) {
  if (!meta.valid_data) return false;
  int task = task_index(msg.task);
  const TaskParams none;
  const TaskParams& p = task < 0 ? none : tasks_[static_cast<std::size_t>(task)];
  // Only the partition tells who may write a task (DDS-Security grants partitions, not keys).
  if (meta.partition_task && *meta.partition_task != msg.task) {
    refuse(msg, "written in the partition of task '" + *meta.partition_task + "'", p.version);
    return false;
  }
  // Isolation of systems: only learners bound to this actor's current run may steer it.
  if (msg.actor_id != actor_.actor_id() || msg.epoch != actor_.epoch()) {
    refuse_foreign(msg, meta);
    return false;
  }
  const std::string problem = check_params(msg, num_params_, p.known, p.learner_id, p.version);
  if (!problem.empty()) {
    refuse(msg, problem, p.version);
    return false;
  }
  if (outranked(p, msg)) {
    refuse_outranked(msg, meta, p);
    return false;
  }
  if (task < 0) {
    // A task the environment does not know (a learner's --reward): it joins as a new task index.
    if (names_.size() >= static_cast<std::size_t>(kMaxPolicyId)) {
      refuse(msg, "already " + std::to_string(names_.size()) + " tasks (at most " + std::to_string(kMaxPolicyId) + ")", 0);
      return false;
    }
    task = static_cast<int>(actor_.add_task());
    names_.push_back(msg.task);
    tasks_.emplace_back().theta.assign(num_params_, 0.0);
  }
  accept(static_cast<std::size_t>(task), msg, meta);
  return true;
}

void BehaviorParams::accept(std::size_t task, const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta) {
  TaskParams& p = tasks_[task];
  if (p.known && p.learner_id != msg.learner_id) {
    ++switches_;
    spdlog::warn("task {}: now following learner {:016x} (was {:016x}{}) at step {}, version {}", msg.task,
                 msg.learner_id, p.learner_id, p.orphaned ? ", gone" : "", actor_.next_seq(), msg.version);
    record("switched", task);
  }
  p.orphaned = false;
  std::copy(msg.theta.begin(), msg.theta.end(), p.theta.begin());
  p.version = msg.version;
  p.learner_id = msg.learner_id;
  p.publisher = meta.publisher;
  p.fresh_at = std::max(p.fresh_at, msg.stream_seq);
  p.publish_every = msg.publish_every;
  p.strength = msg.ownership_strength;
  ++accepted_;
  if (!p.known) {
    p.known = true;
    p.fresh_at = std::max(msg.stream_seq, actor_.next_seq());  // a late joiner starts from the live stream
    spdlog::info("task {} joined the schedule at step {} (learner {:016x}, version {})", msg.task, actor_.next_seq(),
                 msg.learner_id, msg.version);
    record("joined", task);
  }
  actor_.set_params(task, p.theta.data(), p.version);
}

std::uint64_t BehaviorParams::lag(std::uint64_t step) const {
  std::uint64_t worst = 0;
  for (std::size_t k = 0; k < tasks_.size(); ++k) worst = std::max(worst, lag_of(static_cast<std::int32_t>(k), step));
  return worst;
}

std::uint64_t BehaviorParams::lag_of(std::int32_t task, std::uint64_t step) const {
  if (task < 0 || static_cast<std::size_t>(task) >= tasks_.size()) return 0;
  const TaskParams& p = tasks_[static_cast<std::size_t>(task)];
  return p.known && !p.orphaned && step > p.fresh_at ? step - p.fresh_at : 0;
}

bool BehaviorParams::outranked(const TaskParams& p, const dds::PolicyParamsMsg& msg) {
  // The reader's exclusive ownership should hide these, but Fast DDS 2.9 can still hand out a
  // sample the weaker writer sent just before a stronger one took over (seen: one queued standby
  // sample between the restarted primary's first two). Following it would flap the task.
  return p.known && !p.orphaned && msg.learner_id != p.learner_id && msg.ownership_strength < p.strength;
}

void BehaviorParams::refuse_outranked(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta,
                                      const TaskParams& followed) {
  ++outranked_;
  if (outranked_logged_.insert(meta.publisher).second)
    spdlog::info(
        "task {}: parameters of learner {:016x} (ownership strength {}) outranked: following learner {:016x} "
        "(strength {}) at step {} (logged once per learner)",
        msg.task, msg.learner_id, msg.ownership_strength, followed.learner_id, followed.strength, actor_.next_seq());
}

void BehaviorParams::lost(std::uint64_t publisher, Clock::time_point now,
                          const std::function<bool(const std::string&)>& may_take_over) {
  for (std::size_t k = 0; k < tasks_.size(); ++k) {
    TaskParams& p = tasks_[k];
    if (!p.known || p.orphaned || p.publisher != publisher) continue;
    if (!may_take_over(names_[k])) {
      forget(k);
      continue;
    }
    p.orphaned = true;  // a standby's next sample takes over (DDS ownership passed to it)
    p.orphaned_at = now;
  }
}

void BehaviorParams::expire(Clock::time_point now) {
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (tasks_[k].known && tasks_[k].orphaned && now - tasks_[k].orphaned_at >= handover_) forget(k);
}

std::size_t BehaviorParams::known_count() const {
  std::size_t n = 0;
  for (const TaskParams& p : tasks_) n += p.known;
  return n;
}

std::vector<std::string> BehaviorParams::known_tasks() const {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (tasks_[k].known) names.push_back(names_[k]);
  return names;
}

bool BehaviorParams::stale(std::uint64_t step, std::uint64_t max_lag, std::uint64_t batch) const {
  for (const TaskParams& p : tasks_)
    // A task in hand-over is never waited for: the standby publishes only once it gets new steps.
    if (p.known && !p.orphaned && p.fresh_at + std::max(max_lag, p.publish_every + batch) < step) return true;
  return false;
}

void BehaviorParams::refuse(const dds::PolicyParamsMsg& msg, const std::string& problem, std::uint32_t kept_version) {
  ++rejected_;
  // Individually at first, then every 100th: a misbehaving peer must not flood the log.
  if (rejected_ <= 20 || rejected_ % 100 == 0)
    spdlog::warn(
        "rejected parameters of task '{}' version {} from learner {:016x}: {}; keeping version {} ({} "
        "rejected so far)",
        msg.task, msg.version, msg.learner_id, problem, kept_version, rejected_);
}

void BehaviorParams::refuse_foreign(const dds::PolicyParamsMsg& msg, const dds::SampleMeta& meta) {
  ++foreign_;
  // Once per publisher: a learner of another system or run is no fault, but worth one line.
  if (foreign_logged_.insert(meta.publisher).second)
    spdlog::info(
        "ignoring parameters of task '{}' from learner {:016x}: bound to actor {:016x} epoch {}, this is actor "
        "{:016x} epoch {} (another system, a sample for another actor of this fleet, or a learner not yet following "
        "this run; logged once per learner)",
        msg.task, msg.learner_id, msg.actor_id, msg.epoch, actor_.actor_id(), actor_.epoch());
}

void BehaviorParams::forget(std::size_t task) {
  tasks_[task].known = false;
  tasks_[task].orphaned = false;
  tasks_[task].fresh_at = 0;
  actor_.forget_params(task);
  spdlog::info("task {} left the schedule at step {} (learner {:016x} gone)", names_[task],
               actor_.next_seq(), tasks_[task].learner_id);
  record("left", task);
}

void BehaviorParams::record(const char* event, std::size_t task) {
  events_.push_back({{"event", event}, {"task", names_[task]}, {"step", actor_.next_seq()}});
}

}  // namespace chorus
