// FleetLearner (docs/fleet.md): one task learner fed by several actors' streams, each stream
// with its own traces and θ (and the critic's values) shared. Held bit for bit to plain
// Learners, one per stream, handing the shared values on (the bookkeeping), and to a dense
// two-trace-set reference written here (the mathematics, to rounding); gaps, epochs and the
// stream limit each touch one stream only.
#include <catch2/catch.hpp>

#include <cmath>
#include <map>
#include <string>
#include <vector>

#include "chorus/fleet.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/maze.hpp"
#include "chorus/registry.hpp"
#include "stream_test_support.hpp"

using namespace chorus;

namespace {

/// The maze's configuration text (the default layout).
const std::string& maze_text() {
  static const std::string text = load_env_config({});
  return text;
}

/// `steps` maze transitions of actor `actor_id` (test::maze_stream relabelled).
TransitionBatch actor_stream(std::uint64_t actor_id, int steps, std::uint64_t seed, const char* schedule) {
  TransitionBatch stream = test::maze_stream(steps, seed, schedule);
  stream.actor_id = actor_id;
  return stream;
}

using test::slice;

/// Two actors' streams cut into batches of uneven sizes and interleaved A, B, A, B, ...
/// (one stream fixed behavior, the other switching over random parameters).
std::vector<TransitionBatch> interleaved_batches(int steps_each) {
  const TransitionBatch a = actor_stream(7, steps_each, 61, "fixed");
  const TransitionBatch b = actor_stream(9, steps_each, 62, "switching");
  std::vector<TransitionBatch> out;
  std::size_t at_a = 0, at_b = 0;
  for (std::size_t round = 0; at_a < a.size() || at_b < b.size(); ++round) {
    const std::size_t size_a = 17 + (round * 37) % 190, size_b = 29 + (round * 53) % 150;
    if (at_a < a.size()) out.push_back(slice(a, at_a, std::min(a.size(), at_a + size_a)));
    if (at_b < b.size()) out.push_back(slice(b, at_b, std::min(b.size(), at_b + size_b)));
    at_a = std::min(a.size(), at_a + size_a);
    at_b = std::min(b.size(), at_b + size_b);
  }
  return out;
}

double max_abs_difference(const std::vector<double>& x, const std::vector<double>& y) {
  REQUIRE(x.size() == y.size());
  double worst = 0.0;
  for (std::size_t i = 0; i < x.size(); ++i) worst = std::max(worst, std::fabs(x[i] - y[i]));
  return worst;
}

bool all_zero(const std::vector<double>& x) {
  for (const double v : x)
    if (v != 0.0) return false;
  return true;
}

/// The fleet's updates by hand with plain Learners, one per stream: before each batch the
/// shared values (θ; for the critic its w and r̄ too) are handed from the learner that took
/// the previous batch to the stream's own learner.
struct PerStreamLearners {
  const Policy& policy;
  LearnerOptions options;
  std::map<std::uint64_t, Learner> learners;
  Learner* last = nullptr;

  void consume(const TransitionBatch& batch) {
    auto found = learners.find(batch.actor_id);
    if (found == learners.end()) found = learners.emplace(batch.actor_id, Learner(policy, 2, 4, options)).first;
    Learner& next = found->second;
    if (last != nullptr && last != &next) {
      if (options.estimator == Estimator::kCritic) {
        LearnerState state = next.state();  // its own traces, the shared values of the last
        const LearnerState shared = last->state();
        state.theta = shared.theta;
        state.critic.weights = shared.critic.weights;
        state.critic.reward_rate = shared.critic.reward_rate;
        state.actor_rms = shared.actor_rms;
        next.restore(state);
      } else {
        next.set_theta(last->theta());
      }
    }
    const auto shape = make_environment("maze", maze_text(), 1)->shape();
    REQUIRE(next.consume(batch, shape) == BatchProblem::kOk);
    last = &next;
  }
};

/// A stream's own quantities in the dense reference.
struct DenseTraces {
  double L = 0.0;
  std::vector<double> trace, dbar;       // ē, Δθ̄ (reinforce)
  std::vector<double> z_value, z_theta;  // the critic's z, the actor's z_θ (critic)
  bool pending = false;
  std::size_t pending_state = 0;
  std::vector<double> pending_e;
  double pending_rho = 0.0, pending_r = 0.0;
  std::uint64_t next_seq = 0;
};

/// Figure 1 (reinforce) and the differential actor-critic (critic) over several streams,
/// dense and plain: θ, w and r̄ shared, one DenseTraces per actor; a gap zeroes the stream's
/// L, ē, z, z_θ and its waiting step. Maze only (tabular softmax, one-hot critic features).
struct DenseFleet {
  const TabularSoftmaxPolicy& policy;
  LearnerOptions options;
  std::size_t task;
  std::vector<double> theta, w;
  double rbar = 0.0;
  std::map<std::uint64_t, DenseTraces> streams;

  DenseFleet(const TabularSoftmaxPolicy& p, LearnerOptions o, std::size_t k)
      : policy(p), options(o), task(k), theta(p.num_params(), 0.0), w(p.num_value_features(), 0.0) {}

  DenseTraces& stream_of(const TransitionBatch& batch) {
    auto found = streams.find(batch.actor_id);
    if (found == streams.end()) {
      DenseTraces fresh;
      fresh.trace.assign(theta.size(), 0.0);
      fresh.dbar.assign(theta.size(), 0.0);
      fresh.z_value.assign(w.size(), 0.0);
      fresh.z_theta.assign(theta.size(), 0.0);
      fresh.next_seq = batch.first_seq;
      found = streams.emplace(batch.actor_id, fresh).first;
    }
    return found->second;
  }
  void consume(const TransitionBatch& batch) {
    DenseTraces& s = stream_of(batch);
    if (batch.first_seq > s.next_seq) {  // a gap: this stream's traces start again
      s.L = 0.0;
      std::fill(s.trace.begin(), s.trace.end(), 0.0);
      std::fill(s.z_value.begin(), s.z_value.end(), 0.0);
      std::fill(s.z_theta.begin(), s.z_theta.end(), 0.0);
      s.pending = false;
    }
    for (std::size_t i = 0; i < batch.size(); ++i) {
      const auto state = static_cast<std::size_t>(batch.observation(i)[0]);
      const auto action = static_cast<std::size_t>(batch.action(i)[0]);
      step(s, state, action, batch.behavior_prob[i], batch.reward(i)[task]);
    }
    s.next_seq = batch.first_seq + batch.size();
  }
  void step(DenseTraces& s, std::size_t state, std::size_t action, double behavior_prob, double reward) {
    const std::size_t na = policy.num_actions();
    std::vector<double> probs(na), e(theta.size(), 0.0);
    policy.probabilities(theta.data(), state, probs.data());
    for (std::size_t b = 0; b < na; ++b) e[state * na + b] = (b == action ? 1.0 : 0.0) - probs[b];
    double rho = probs[action] / behavior_prob;
    if (options.truncate > 0) rho = std::min(rho, options.truncate);
    if (options.estimator == Estimator::kCritic) {
      close(s, state);
      s.pending = true;
      s.pending_state = state;
      s.pending_e = e;
      s.pending_rho = rho;
      s.pending_r = reward;
      return;
    }
    const double g = options.gamma;
    s.L = (1.0 + g * s.L) * rho;
    double norm = 0.0;
    for (std::size_t i = 0; i < theta.size(); ++i) {
      s.trace[i] = s.L * e[i] + g * rho * s.trace[i];
      s.dbar[i] = (reward - options.baseline_value) * s.trace[i] + g * s.dbar[i];
      norm += std::fabs(s.dbar[i]);
    }
    if (norm > 0)
      for (std::size_t i = 0; i < theta.size(); ++i) theta[i] += options.alpha * s.dbar[i] / norm;
  }
  /// The waiting step of stream `s`, now that its successor state `next` is known.
  void close(DenseTraces& s, std::size_t next) {
    if (!s.pending) return;
    s.pending = false;
    const double rho = s.pending_rho;
    const double delta = s.pending_r - rbar + w[next] - w[s.pending_state];
    const CriticOptions& c = options.critic;
    for (std::size_t i = 0; i < w.size(); ++i) {
      s.z_value[i] = rho * (c.lambda * s.z_value[i] + (i == s.pending_state ? 1.0 : 0.0));
      w[i] += c.step * delta * s.z_value[i];
    }
    rbar += c.rate_ratio * c.step * rho * delta;
    for (std::size_t i = 0; i < theta.size(); ++i) {
      s.z_theta[i] = rho * (options.actor_lambda * s.z_theta[i] + s.pending_e[i]);
      theta[i] += options.alpha * delta * s.z_theta[i];
    }
  }
};

const EnvShape& maze_shape() {
  static const EnvShape shape = make_environment("maze", maze_text(), 1)->shape();
  return shape;
}

}  // namespace

TEST_CASE("a fleet learner fed two interleaved streams equals one plain learner per stream, bit for bit",
          "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const std::vector<TransitionBatch> batches = interleaved_batches(6000);
  for (const char* preset : {"paper", "recommended", "recommended onpolicy"}) {
    INFO("preset " << preset);
    const bool onpolicy = std::string(preset) == "recommended onpolicy";
    LearnerOptions options = resolve_learner_options("maze", onpolicy ? "recommended" : preset, {});
    if (onpolicy) options.mode = LearnerMode::kOnPolicy;  // per-stream hand-overs (stream 9 switches)
    FleetLearner fleet(*policy, 2, 4, options, 8);
    PerStreamLearners reference{*policy, options, {}, nullptr};
    for (const TransitionBatch& batch : batches) {
      REQUIRE(fleet.consume(batch, maze_shape()) == BatchProblem::kOk);
      reference.consume(batch);
    }
    CHECK(fleet.learner().theta() == reference.last->theta());
    CHECK(fleet.learner().state().critic.weights == reference.last->state().critic.weights);
    CHECK(fleet.learner().theta() != policy->initial_params());
    REQUIRE(fleet.num_streams() == 2);
    for (const StreamInfo& info : fleet.streams()) {
      INFO("actor " << info.id.actor_id);
      const Learner& own = reference.learners.at(info.id.actor_id);
      CHECK(info.next_seq == own.next_seq());
      CHECK(info.counters.steps_trained == own.counters().steps_trained);
      CHECK(info.counters.gaps == 0);
    }
    if (onpolicy) {
      CHECK(fleet.learner().counters().steps_skipped_other > 0);
      CHECK(fleet.learner().counters().trace_resets > 0);
    } else {
      CHECK(fleet.learner().counters().steps_trained == 12000);
    }
  }
}

TEST_CASE("a fleet learner fed two interleaved streams equals a dense two-trace-set reference", "[fleet]") {
  const MazeLayout layout = MazeLayout::parse(maze_text(), "maze");
  const TabularSoftmaxPolicy policy(layout.num_states(), 4);
  const std::vector<TransitionBatch> batches = interleaved_batches(4000);
  for (const char* preset : {"paper", "recommended"}) {
    INFO("preset " << preset);
    const LearnerOptions options = resolve_learner_options("maze", preset, {});
    FleetLearner fleet(policy, 2, 4, options, 8);
    DenseFleet dense(policy, options, 2);
    // A gap in one stream on the way: the 11th batch (actor 7's) loses its first 5 steps.
    for (std::size_t k = 0; k < batches.size(); ++k) {
      const TransitionBatch batch = k == 10 ? slice(batches[k], 5, batches[k].size()) : batches[k];
      REQUIRE(fleet.consume(batch, maze_shape()) == BatchProblem::kOk);
      dense.consume(batch);
    }
    REQUIRE(fleet.streams()[0].id.actor_id == 7);
    CHECK(fleet.streams()[0].counters.gaps == 1);
    CHECK(fleet.streams()[1].counters.gaps == 0);
    CHECK(max_abs_difference(fleet.learner().theta(), dense.theta) < 1e-8);
    if (options.estimator == Estimator::kCritic) {
      CHECK(max_abs_difference(fleet.learner().state().critic.weights, dense.w) < 1e-8);
      CHECK(fleet.learner().state().critic.reward_rate == Approx(dense.rbar).epsilon(1e-9));
    } else {
      CHECK(max_abs_difference(fleet.learner().averaged_update(), dense.streams.at(9).dbar) < 1e-8);
    }
    CHECK(max_abs_difference(fleet.learner().theta(), policy.initial_params()) > 0.1);
  }
}

TEST_CASE("a negative control: one trace set for two interleaved streams differs from the fleet", "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const std::vector<TransitionBatch> batches = interleaved_batches(3000);
  const LearnerOptions options = resolve_learner_options("maze", "recommended", {});
  FleetLearner fleet(*policy, 2, 4, options, 8);
  Learner mixed(*policy, 2, 4, options);
  for (const TransitionBatch& batch : batches) {
    REQUIRE(fleet.consume(batch, maze_shape()) == BatchProblem::kOk);
    for (std::size_t i = 0; i < batch.size(); ++i)  // one trace set, as if both actors were one
      mixed.step(batch.observation(i), batch.action(i), batch.behavior_prob[i], batch.reward(i),
                 batch.behavior_policy[i]);
  }
  CHECK(max_abs_difference(fleet.learner().theta(), mixed.theta()) > 1e-6);
}

namespace {

/// Parts of the active stream's traces in a Learner's state (ē, L, the critic's traces and
/// waiting step).
struct TraceView {
  std::vector<double> trace, critic_trace, actor_trace, pending_value;
  double L = 0.0;
  bool pending = false;
  bool operator==(const TraceView& o) const {
    return trace == o.trace && critic_trace == o.critic_trace && actor_trace == o.actor_trace &&
           pending_value == o.pending_value && L == o.L && pending == o.pending;
  }
  bool zero() const { return all_zero(trace) && all_zero(critic_trace) && all_zero(actor_trace) && L == 0 && !pending; }
};

TraceView traces_of(const Learner& learner) {
  const LearnerState s = learner.state();
  return {s.trace, s.critic.trace, s.actor_trace, s.pending_value, s.likelihood_ratio, s.have_pending};
}

/// Makes `actor_id`'s stream the active one without learning a step (an empty range).
void activate(FleetLearner& fleet, const TransitionBatch& next_of_actor) { fleet.consume_steps(next_of_actor, 0, 0); }

}  // namespace

TEST_CASE("in a fleet learner a gap or a new epoch of one stream resets that stream's traces only", "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const TransitionBatch a = actor_stream(7, 900, 71, "fixed");
  const TransitionBatch b = actor_stream(9, 900, 72, "switching");
  for (const char* preset : {"paper", "recommended"}) {
    for (const bool epoch_change : {false, true}) {
      INFO("preset " << preset << (epoch_change ? ", epoch change" : ", gap"));
      FleetLearner fleet(*policy, 2, 4, resolve_learner_options("maze", preset, {}), 8);
      REQUIRE(fleet.consume(slice(a, 0, 400), maze_shape()) == BatchProblem::kOk);
      REQUIRE(fleet.consume(slice(b, 0, 400), maze_shape()) == BatchProblem::kOk);
      const TraceView b_before = traces_of(fleet.learner());
      activate(fleet, slice(a, 400, 900));
      const TraceView a_before = traces_of(fleet.learner());
      REQUIRE_FALSE(a_before.zero());
      REQUIRE_FALSE(b_before.zero());
      // Actor 7 resumes 100 steps later (a gap), or restarted (epoch 1, numbering from 0).
      TransitionBatch next = slice(a, 500, 900);
      if (epoch_change) {
        next.epoch = 1;
        next.first_seq = 0;
      }
      activate(fleet, next);
      CHECK(traces_of(fleet.learner()).zero());
      activate(fleet, slice(b, 400, 900));
      CHECK(traces_of(fleet.learner()) == b_before);  // bit for bit
      const std::vector<StreamInfo> streams = fleet.streams();
      CHECK(streams[0].counters.gaps == (epoch_change ? 0 : 1));
      CHECK(streams[0].counters.steps_missed == (epoch_change ? 0 : 100));
      CHECK(streams[0].counters.epoch_changes == (epoch_change ? 1 : 0));
      CHECK(streams[0].id.epoch == (epoch_change ? 1u : 0u));
      CHECK(streams[0].next_seq == (epoch_change ? 0u : 500u));
      CHECK(streams[1].counters.gaps == 0);
      CHECK(streams[1].counters.epoch_changes == 0);
      CHECK(streams[1].counters.trace_resets == 0);
    }
  }
}

TEST_CASE("with one stream a fleet learner is the plain learner, bit for bit", "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const TransitionBatch a = actor_stream(7, 3000, 81, "switching");
  std::vector<TransitionBatch> batches = {slice(a, 0, 700), slice(a, 700, 1500), slice(a, 1600, 2200),
                                          slice(a, 2200, 3000)};  // a gap of 100 steps
  batches[3].epoch = 2;                                           // and a restart
  for (const char* preset : {"paper", "recommended"}) {
    for (const std::size_t limit : {std::size_t{1}, std::size_t{4}}) {
      INFO("preset " << preset << ", stream limit " << limit);
      const LearnerOptions options = resolve_learner_options("maze", preset, {});
      FleetLearner fleet(*policy, 2, 4, options, limit);
      Learner plain(*policy, 2, 4, options);
      for (const TransitionBatch& batch : batches) {
        REQUIRE(fleet.consume(batch, maze_shape()) == BatchProblem::kOk);
        REQUIRE(plain.consume(batch, maze_shape()) == BatchProblem::kOk);
      }
      CHECK(fleet.learner().theta() == plain.theta());
      CHECK(fleet.learner().averaged_update() == plain.averaged_update());
      CHECK(fleet.learner().counters().trace_resets == plain.counters().trace_resets);
      CHECK(fleet.learner().counters().gaps == 1);
      CHECK(fleet.learner().counters().epoch_changes == 1);
      CHECK(fleet.streams().at(0).counters.steps_trained == plain.counters().steps_trained);
    }
  }
}

TEST_CASE("a fleet learner past its stream limit evicts the stream fed least recently", "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const LearnerOptions options = resolve_learner_options("maze", "paper", {});
  std::vector<TransitionBatch> actors;
  for (std::uint64_t id = 1; id <= 3; ++id) actors.push_back(actor_stream(id, 600, 90 + id, "fixed"));
  FleetLearner fleet(*policy, 2, 4, options, 2);
  REQUIRE(fleet.consume(slice(actors[0], 0, 200), maze_shape()) == BatchProblem::kOk);
  REQUIRE(fleet.consume(slice(actors[1], 0, 200), maze_shape()) == BatchProblem::kOk);
  REQUIRE(fleet.consume(slice(actors[0], 200, 400), maze_shape()) == BatchProblem::kOk);  // 1 fed after 2
  REQUIRE(fleet.consume(slice(actors[2], 0, 200), maze_shape()) == BatchProblem::kOk);    // evicts 2
  CHECK(fleet.evictions() == 1);
  REQUIRE(fleet.num_streams() == 2);
  CHECK(fleet.streams()[0].id.actor_id == 1);
  CHECK(fleet.streams()[1].id.actor_id == 3);
  // Actor 2 comes back: a new stream (fresh traces, no gap counted for the steps it missed),
  // and actor 1, now the least recent, goes.
  REQUIRE(fleet.consume(slice(actors[1], 300, 600), maze_shape()) == BatchProblem::kOk);
  CHECK(fleet.evictions() == 2);
  const std::vector<StreamInfo> streams = fleet.streams();
  REQUIRE(streams.size() == 2);
  CHECK(streams[0].id.actor_id == 2);
  CHECK(streams[0].counters.gaps == 0);
  CHECK(streams[0].counters.steps_trained == 300);
  CHECK(streams[0].next_seq == 600);
  CHECK(streams[1].id.actor_id == 3);
  CHECK(fleet.learner().counters().gaps == 0);
  CHECK_THROWS_WITH(FleetLearner(*policy, 2, 4, options, 0), Catch::Contains("stream limit 0"));
}

TEST_CASE("a fleet learner forgets a dropped stream and keeps the others and theta", "[fleet]") {
  const auto policy = make_policy("maze", maze_text());
  const LearnerOptions options = resolve_learner_options("maze", "recommended", {});
  const TransitionBatch a = actor_stream(7, 800, 51, "fixed");
  const TransitionBatch b = actor_stream(9, 800, 52, "switching");
  FleetLearner fleet(*policy, 2, 4, options, 8);
  REQUIRE(fleet.consume(slice(b, 0, 300), maze_shape()) == BatchProblem::kOk);
  const TraceView b_before = traces_of(fleet.learner());
  REQUIRE(fleet.consume(slice(a, 0, 300), maze_shape()) == BatchProblem::kOk);
  const std::vector<double> theta = fleet.learner().theta();
  CHECK(fleet.drop(7));  // the active stream
  CHECK_FALSE(fleet.drop(7));
  CHECK(fleet.num_streams() == 1);
  CHECK(fleet.learner().theta() == theta);
  activate(fleet, slice(b, 300, 800));
  CHECK(traces_of(fleet.learner()) == b_before);
  CHECK(fleet.drop(9));  // then actor 7 is back: fresh traces
  REQUIRE(fleet.consume(slice(a, 300, 301), maze_shape()) == BatchProblem::kOk);
  CHECK(fleet.streams().at(0).counters.gaps == 0);
  CHECK(fleet.streams().at(0).counters.steps_trained == 1);
  CHECK(fleet.learner().counters().gaps == 0);
}
