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

BehaviorParams::BehaviorParams(const EnvShape& shape, std::size_t num_params, BehaviorActor& actor)
    : names_(shape.reward_names), num_params_(num_params), actor_(actor), tasks_(shape.reward_names.size()) {
  for (TaskParams& p : tasks_) p.theta.assign(num_params, 0.0);
}

int BehaviorParams::task_index(const std::string& task) const {
  const auto found = std::find(names_.begin(), names_.end(), task);
  return found == names_.end() ? -1 : static_cast<int>(found - names_.begin());
}

void BehaviorParams::poll(dds::Reader<dds::PolicyParamsMsg>& reader) {
  dds::PolicyParamsMsg msg;
  dds::SampleMeta meta;
  while (reader.take(msg, &meta)) receive(msg, meta);
  for (std::uint64_t publisher : reader.take_lost_publishers()) lost(publisher);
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
  const std::string problem = check_params(msg, num_params_, p.known, p.learner_id, p.version);
  if (!problem.empty()) {
    refuse(msg, problem, p.version);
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
    record("joined", task);
  }
  actor_.set_params(task, p.theta.data(), p.version);
}

void BehaviorParams::lost(std::uint64_t publisher) {
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (tasks_[k].known && tasks_[k].publisher == publisher) forget(k);
}

std::size_t BehaviorParams::known_count() const {
  std::size_t n = 0;
  for (const TaskParams& p : tasks_) n += p.known;
  return n;
}

std::string BehaviorParams::task_name(std::int32_t task) const {
  return task == kInitialPolicy ? "initial" : names_.at(static_cast<std::size_t>(task));
}

std::vector<std::string> BehaviorParams::known_tasks() const {
  std::vector<std::string> names;
  for (std::size_t k = 0; k < tasks_.size(); ++k)
    if (tasks_[k].known) names.push_back(names_[k]);
  return names;
}

bool BehaviorParams::stale(std::uint64_t step, std::uint64_t max_lag, std::uint64_t batch) const {
  for (const TaskParams& p : tasks_)
    if (p.known && p.fresh_at + std::max(max_lag, p.publish_every + batch) < step) return true;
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

void BehaviorParams::forget(std::size_t task) {
  tasks_[task].known = false;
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
