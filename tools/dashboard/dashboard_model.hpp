#pragma once
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace chorus::dashboard {

/// One point of a series: the x value (an actor step, or seconds) and the value there.
struct SeriesPoint {
  double x = 0.0;
  double value = 0.0;
};

/// A bounded series: at most `max_points` points; beyond that every other older point is
/// dropped (the shape stays, memory is bounded; the latest point is always kept).
class Series {
 public:
  explicit Series(std::size_t max_points = 2000) : max_points_(max_points) {}
  /// Appends (x, value); a point at the same x replaces the last; a smaller x starts anew.
  void add(double x, double value);
  /// The points as [[x, value], ...].
  nlohmann::json json() const;
  /// Number of points.
  std::size_t size() const { return points_.size(); }

 private:
  std::size_t max_points_;
  std::vector<SeriesPoint> points_;
};

/// What `chorus-monitor serve` shows, built from ActorStatus and LearnerStatus samples (as the
/// observer's JSON) or from a finished run's curves: the latest status of each actor and
/// learner; per task the metric curve and the learner's ρ mean and max, effective sample
/// size, lag, gaps and trace resets over steps; the actor's rate over time; and the events
/// (a learner or actor seen first, gone silent for longer than the lease, finished).
/// Thread-safe: samples arrive on middleware threads while the HTTP server reads state_json().
class DashboardModel {
 public:
  /// `lease`: seconds without a status after which a process is reported gone.
  explicit DashboardModel(double lease = 5.0, std::size_t max_points = 2000) : lease_(lease), max_points_(max_points) {}

  /// An ActorStatus sample received at `seconds` (the dashboard's clock).
  void on_actor(const nlohmann::json& status, double seconds);
  /// A LearnerStatus sample received at `seconds`.
  void on_learner(const nlohmann::json& status, double seconds);
  /// A curve row of a finished run (curves.csv): `task`'s `metric` at `step`.
  void on_curve_row(const std::string& task, const std::string& metric, std::uint64_t step, double value);

  /// Everything the page draws, as of `now`: {"actors", "learners" (latest samples with
  /// "age"), "curves" {task: [[step, value]]}, "series" {task: {name: [[step, value]]}},
  /// "actor_rate" {actor: [[seconds, steps/s]]}, "events" [{"t", "what"}], "metric", "updated"}.
  nlohmann::json state_json(double now);

 private:
  struct Tracked {
    nlohmann::json status;
    double received = 0.0;
    bool gone = false;
  };
  Series& series(std::map<std::string, Series>& map, const std::string& key);
  void note(double t, const std::string& what);
  void expire(double now);

  double lease_;
  std::size_t max_points_;
  std::mutex mutex_;
  std::map<std::string, Tracked> actors_;    // by actor id
  std::map<std::string, Tracked> learners_;  // by task/learner id
  std::map<std::string, Series> curves_;
  std::map<std::string, std::map<std::string, Series>> learner_series_;  // task -> name -> series
  std::map<std::string, Series> actor_rate_;
  nlohmann::json events_ = nlohmann::json::array();
  std::string metric_;
  double updated_ = 0.0;
};

/// The dashboard's HTML page (Chart.js from /chart.js, state from /api/events or /api/state).
const std::string& dashboard_page();

}  // namespace chorus::dashboard
