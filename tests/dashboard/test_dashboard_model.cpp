// DashboardModel: the latest statuses and the curves the page draws, from hand-built samples.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "dashboard_model.hpp"

using chorus::dashboard::DashboardModel;

namespace {
nlohmann::json learner(const char* task, std::uint64_t step, double metric) {
  return {{"task", task}, {"learner_id", 7}, {"next_seq", step}, {"metric", "exact_goal_rate"},
          {"metric_value", metric}};
}
}  // namespace

TEST_CASE("dashboard model: curves from learner statuses, one point per step, NaN skipped", "[dashboard]") {
  DashboardModel model;
  model.on_learner(learner("goal0", 1000, std::numeric_limits<double>::quiet_NaN()), 1.0);
  model.on_learner(learner("goal0", 2000, 10.0), 2.0);
  model.on_learner(learner("goal0", 2000, 11.0), 2.5);  // same step: the value is replaced
  model.on_learner(learner("goal0", 3000, 12.0), 3.0);
  model.on_learner(learner("goal1", 3000, 5.0), 3.0);
  model.on_actor({{"actor_id", 42}, {"steps", 3000}}, 3.0);
  const nlohmann::json state = model.state_json(4.0);
  CHECK(state["curves"]["goal0"] == nlohmann::json::parse("[[2000, 11.0], [3000, 12.0]]"));
  CHECK(state["curves"]["goal1"].size() == 1);
  CHECK(state["metric"] == "exact_goal_rate");
  REQUIRE(state["learners"].size() == 2);
  CHECK(state["learners"][0]["age"].get<double>() == Approx(1.0));
  REQUIRE(state["actors"].size() == 1);
  CHECK(state["actors"][0]["steps"] == 3000);
}

TEST_CASE("dashboard model: a restarted run starts a new curve, and curves stay bounded", "[dashboard]") {
  DashboardModel model(100);
  for (std::uint64_t s = 1; s <= 1000; ++s) model.on_learner(learner("goal2", s * 10, static_cast<double>(s)), 0.0);
  const auto curve = model.state_json(0.0)["curves"]["goal2"];
  CHECK(curve.size() <= 100);
  CHECK(curve.size() >= 50);
  CHECK(curve.front()[0] == 10);
  CHECK(curve.back()[0] == 10000);  // the latest point is always kept
  model.on_learner(learner("goal2", 500, 1.0), 1.0);
  CHECK(model.state_json(1.0)["curves"]["goal2"].size() == 1);
}
