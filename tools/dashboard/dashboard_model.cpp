#include "dashboard_model.hpp"

#include <cmath>

namespace chorus::dashboard {
namespace {

std::string text_of(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return "";
  return it->is_string() ? it->get<std::string>() : it->dump();
}

bool finite_number(const nlohmann::json& j, const char* key, double& out) {
  const auto it = j.find(key);
  if (it == j.end() || !it->is_number()) return false;
  out = it->get<double>();
  return std::isfinite(out);
}

/// The status with "age" added, and 64-bit ids as text (JavaScript numbers hold 53 bits).
nlohmann::json with_age(const nlohmann::json& status, double received, double now) {
  nlohmann::json out = status;
  out["age"] = now - received;
  for (const char* id : {"actor_id", "learner_id"})
    if (out.contains(id) && out[id].is_number()) out[id] = out[id].dump();
  return out;
}

/// The learner status fields drawn over steps.
constexpr const char* kLearnerSeries[] = {"mean_rho", "max_rho", "effective_sample_size", "lag_steps", "gaps",
                                          "trace_resets"};

}  // namespace

void Series::add(double x, double value) {
  if (!points_.empty() && points_.back().x == x) {
    points_.back().value = value;
    return;
  }
  if (!points_.empty() && x < points_.back().x) points_.clear();  // a new run
  points_.push_back({x, value});
  if (points_.size() <= max_points_) return;
  std::vector<SeriesPoint> thinned;
  thinned.reserve(points_.size() / 2 + 1);
  for (std::size_t i = 0; i < points_.size(); i += 2) thinned.push_back(points_[i]);
  if (thinned.back().x != points_.back().x) thinned.push_back(points_.back());
  points_.swap(thinned);
}

nlohmann::json Series::json() const {
  nlohmann::json out = nlohmann::json::array();
  for (const SeriesPoint& p : points_) out.push_back({p.x, p.value});
  return out;
}

Series& DashboardModel::series(std::map<std::string, Series>& map, const std::string& key) {
  return map.try_emplace(key, max_points_).first->second;
}

void DashboardModel::note(double t, const std::string& what) { events_.push_back({{"t", t}, {"what", what}}); }

void DashboardModel::on_actor(const nlohmann::json& status, double seconds) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const std::string id = text_of(status, "actor_id");
  Tracked& tracked = actors_[id];
  if (tracked.status.is_null()) note(seconds, "actor " + id + " (" + text_of(status, "behavior") + ") seen");
  if (tracked.gone) note(seconds, "actor " + id + " back");
  if (status.value("finished", false) && !tracked.status.value("finished", false)) note(seconds, "actor " + id + " finished");
  tracked = {status, seconds, false};
  double rate = 0.0;
  if (finite_number(status, "steps_per_second", rate)) series(actor_rate_, id).add(seconds, rate);
  updated_ = seconds;
}

void DashboardModel::on_learner(const nlohmann::json& status, double seconds) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const std::string task = text_of(status, "task");
  const std::string key = task + "/" + text_of(status, "learner_id");
  Tracked& tracked = learners_[key];
  if (tracked.status.is_null()) note(seconds, "learner of " + task + " joined (" + text_of(status, "mode") + ")");
  if (tracked.gone) note(seconds, "learner of " + task + " back");
  if (status.value("finished", false) && !tracked.status.value("finished", false)) note(seconds, "learner of " + task + " finished");
  tracked = {status, seconds, false};
  updated_ = seconds;
  double step = 0.0, value = 0.0;
  if (!finite_number(status, "next_seq", step)) return;
  for (const char* name : kLearnerSeries)
    if (finite_number(status, name, value)) series(learner_series_[task], name).add(step, value);
  if (!finite_number(status, "metric_value", value)) return;  // NaN before the first evaluation
  if (metric_.empty()) metric_ = text_of(status, "metric");
  series(curves_, task).add(step, value);
}

void DashboardModel::on_curve_row(const std::string& task, const std::string& metric, std::uint64_t step, double value) {
  const std::lock_guard<std::mutex> lock(mutex_);
  if (metric_.empty()) metric_ = metric;
  if (std::isfinite(value)) series(curves_, task).add(static_cast<double>(step), value);
}

void DashboardModel::expire(double now) {
  for (auto* map : {&actors_, &learners_})
    for (auto& [key, tracked] : *map)
      if (!tracked.gone && !tracked.status.value("finished", false) && now - tracked.received > lease_) {
        tracked.gone = true;
        note(now, std::string(map == &actors_ ? "actor " : "learner ") + key + " gone (no status for " +
                      std::to_string(static_cast<int>(lease_)) + " s)");
      }
}

nlohmann::json DashboardModel::state_json(double now) {
  const std::lock_guard<std::mutex> lock(mutex_);
  expire(now);
  nlohmann::json out;
  out["actors"] = nlohmann::json::array();
  for (const auto& [id, t] : actors_) out["actors"].push_back(with_age(t.status, t.received, now));
  out["learners"] = nlohmann::json::array();
  for (const auto& [id, t] : learners_) out["learners"].push_back(with_age(t.status, t.received, now));
  out["curves"] = nlohmann::json::object();
  for (const auto& [task, s] : curves_) out["curves"][task] = s.json();
  out["series"] = nlohmann::json::object();
  for (const auto& [task, named] : learner_series_)
    for (const auto& [name, s] : named) out["series"][task][name] = s.json();
  out["actor_rate"] = nlohmann::json::object();
  for (const auto& [id, s] : actor_rate_) out["actor_rate"][id] = s.json();
  out["events"] = events_;
  out["metric"] = metric_;
  out["updated"] = updated_;
  return out;
}

}  // namespace chorus::dashboard
