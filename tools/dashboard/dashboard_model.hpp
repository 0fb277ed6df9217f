#pragma once
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace chorus::dashboard {

/// One point of a learning curve: the learner's step (its next_seq) and its metric there.
struct CurvePoint {
  std::uint64_t step = 0;
  double value = 0.0;
};

/// What the dashboard shows, built from ActorStatus and LearnerStatus samples (as the
/// observer's JSON): the latest status of each actor and learner, and each task's learning
/// curve from the metric values its learners report. Thread-safe: samples arrive on
/// middleware threads while the HTTP server reads state_json().
class DashboardModel {
 public:
  /// Keeps at most `max_points` points per curve (older points are thinned, every other one).
  explicit DashboardModel(std::size_t max_points = 2000) : max_points_(max_points) {}

  /// An ActorStatus sample received at `seconds` (the dashboard's clock).
  void on_actor(const nlohmann::json& status, double seconds);
  /// A LearnerStatus sample received at `seconds`.
  void on_learner(const nlohmann::json& status, double seconds);

  /// Everything the page draws: {"actors": [...], "learners": [...], "curves": {task:
  /// [[step, value], ...]}, "metric": name, "updated": seconds}. Actors and learners are the
  /// latest samples with "age" (seconds since received) added.
  nlohmann::json state_json(double now) const;

 private:
  struct Latest {
    nlohmann::json status;
    double received = 0.0;
  };
  void add_point(const std::string& task, std::uint64_t step, double value);

  std::size_t max_points_;
  mutable std::mutex mutex_;
  std::map<std::string, Latest> actors_;    // by actor id
  std::map<std::string, Latest> learners_;  // by task and learner id
  std::map<std::string, std::vector<CurvePoint>> curves_;
  std::string metric_;
  double updated_ = 0.0;
};

/// The dashboard's HTML page (Chart.js loaded from /chart.js, state polled from /api/state).
const std::string& dashboard_page();

}  // namespace chorus::dashboard
