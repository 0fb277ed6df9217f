#include "dashboard_model.hpp"

#include <cmath>

namespace chorus::dashboard {
namespace {

std::string text_of(const nlohmann::json& j, const char* key) {
  const auto it = j.find(key);
  if (it == j.end()) return "";
  return it->is_string() ? it->get<std::string>() : it->dump();
}

/// The status with "age" added, and 64-bit ids as text (JavaScript numbers hold 53 bits).
nlohmann::json with_age(const nlohmann::json& status, double received, double now) {
  nlohmann::json out = status;
  out["age"] = now - received;
  for (const char* id : {"actor_id", "learner_id"})
    if (out.contains(id) && out[id].is_number()) out[id] = out[id].dump();
  return out;
}

}  // namespace

void DashboardModel::on_actor(const nlohmann::json& status, double seconds) {
  const std::lock_guard<std::mutex> lock(mutex_);
  actors_[text_of(status, "actor_id")] = {status, seconds};
  updated_ = seconds;
}

void DashboardModel::on_learner(const nlohmann::json& status, double seconds) {
  const std::lock_guard<std::mutex> lock(mutex_);
  const std::string task = text_of(status, "task");
  learners_[task + "/" + text_of(status, "learner_id")] = {status, seconds};
  updated_ = seconds;
  const auto value = status.find("metric_value");
  const auto step = status.find("next_seq");
  if (value == status.end() || step == status.end() || !value->is_number() || !step->is_number()) return;
  const double v = value->get<double>();
  if (!std::isfinite(v)) return;  // before the first evaluation
  if (metric_.empty()) metric_ = text_of(status, "metric");
  add_point(task, step->get<std::uint64_t>(), v);
}

void DashboardModel::add_point(const std::string& task, std::uint64_t step, double value) {
  std::vector<CurvePoint>& curve = curves_[task];
  if (!curve.empty() && curve.back().step == step) {
    curve.back().value = value;
    return;
  }
  if (!curve.empty() && step < curve.back().step) curve.clear();  // a new run of the task
  curve.push_back({step, value});
  if (curve.size() > max_points_) {  // keep every other point: the shape stays, memory is bounded
    std::vector<CurvePoint> thinned;
    thinned.reserve(curve.size() / 2 + 1);
    for (std::size_t i = 0; i < curve.size(); i += 2) thinned.push_back(curve[i]);
    if (thinned.back().step != curve.back().step) thinned.push_back(curve.back());
    curve.swap(thinned);
  }
}

nlohmann::json DashboardModel::state_json(double now) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  nlohmann::json out;
  out["actors"] = nlohmann::json::array();
  for (const auto& [id, latest] : actors_) out["actors"].push_back(with_age(latest.status, latest.received, now));
  out["learners"] = nlohmann::json::array();
  for (const auto& [id, latest] : learners_) out["learners"].push_back(with_age(latest.status, latest.received, now));
  out["curves"] = nlohmann::json::object();
  for (const auto& [task, curve] : curves_) {
    nlohmann::json points = nlohmann::json::array();
    for (const CurvePoint& p : curve) points.push_back({p.step, p.value});
    out["curves"][task] = points;
  }
  out["metric"] = metric_;
  out["updated"] = updated_;
  return out;
}

}  // namespace chorus::dashboard
