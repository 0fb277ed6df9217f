// DashboardModel (chorus-monitor serve): latest statuses, curves, series and events, from
// hand-built samples.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "dashboard_model.hpp"

using chorus::dashboard::DashboardModel;
using chorus::dashboard::Series;

namespace {
nlohmann::json learner(const char* task, std::uint64_t step, double metric) {
  return {{"task", task}, {"learner_id", 7}, {"mode", "offpolicy"}, {"next_seq", step}, {"metric", "exact_goal_rate"},
          {"metric_value", metric}, {"mean_rho", 0.5}, {"gaps", 0}};
}
}  // namespace

TEST_CASE("dashboard model: curves from learner statuses, one point per step, NaN skipped", "[dashboard]") {
  DashboardModel model;
  model.on_learner(learner("goal0", 1000, std::numeric_limits<double>::quiet_NaN()), 1.0);
  model.on_learner(learner("goal0", 2000, 10.0), 2.0);
  model.on_learner(learner("goal0", 2000, 11.0), 2.5);  // same step: the value is replaced
  model.on_learner(learner("goal0", 3000, 12.0), 3.0);
  model.on_learner(learner("goal1", 3000, 5.0), 3.0);
  model.on_actor({{"actor_id", 42}, {"steps", 3000}, {"steps_per_second", 800.0}, {"behavior", "switching"}}, 3.0);
  const nlohmann::json state = model.state_json(4.0);
  CHECK(state["curves"]["goal0"] == nlohmann::json::parse("[[2000.0, 11.0], [3000.0, 12.0]]"));
  CHECK(state["curves"]["goal1"].size() == 1);
  CHECK(state["series"]["goal0"]["mean_rho"].size() == 3);  // NaN metric or not, the status counts
  CHECK(state["series"]["goal0"]["gaps"].size() == 3);
  CHECK(state["actor_rate"]["42"] == nlohmann::json::parse("[[3.0, 800.0]]"));
  CHECK(state["metric"] == "exact_goal_rate");
  REQUIRE(state["learners"].size() == 2);
  CHECK(state["learners"][0]["age"].get<double>() == Approx(1.0));
  CHECK(state["learners"][0]["learner_id"] == "7");  // 64-bit ids as text
  REQUIRE(state["actors"].size() == 1);
  CHECK(state["actors"][0]["actor_id"] == "42");
}

TEST_CASE("dashboard model: events for joins, silence beyond the lease, returns and finishing", "[dashboard]") {
  DashboardModel model(5.0);
  model.on_learner(learner("goal2", 100, 1.0), 0.0);
  CHECK(model.state_json(1.0)["events"].size() == 1);
  CHECK(model.state_json(4.0)["events"].size() == 1);  // within the lease: not gone
  const auto gone = model.state_json(6.0)["events"];
  REQUIRE(gone.size() == 2);
  CHECK(gone[1]["what"].get<std::string>().find("gone") != std::string::npos);
  model.on_learner(learner("goal2", 200, 2.0), 7.0);
  nlohmann::json finished = learner("goal2", 300, 3.0);
  finished["finished"] = true;
  model.on_learner(finished, 8.0);
  const auto events = model.state_json(30.0)["events"];  // a finished learner never goes "gone"
  REQUIRE(events.size() == 4);
  CHECK(events[2]["what"].get<std::string>().find("back") != std::string::npos);
  CHECK(events[3]["what"].get<std::string>().find("finished") != std::string::npos);
}

TEST_CASE("dashboard model: series stay bounded, keep the latest point, and restart on a smaller x", "[dashboard]") {
  Series s(100);
  for (int i = 1; i <= 1000; ++i) s.add(i * 10.0, i);
  const auto points = s.json();
  CHECK(points.size() <= 100);
  CHECK(points.size() >= 50);
  CHECK(points.front()[0] == 10.0);
  CHECK(points.back()[0] == 10000.0);
  s.add(5.0, 1.0);
  CHECK(s.size() == 1);
}

TEST_CASE("dashboard model: a finished run's curve rows", "[dashboard]") {
  DashboardModel model;
  model.on_curve_row("goal0", "exact_goal_rate", 0, 4.0);
  model.on_curve_row("goal0", "exact_goal_rate", 1000, 40.0);
  const auto state = model.state_json(0.0);
  CHECK(state["curves"]["goal0"] == nlohmann::json::parse("[[0.0, 4.0], [1000.0, 40.0]]"));
  CHECK(state["metric"] == "exact_goal_rate");
}
