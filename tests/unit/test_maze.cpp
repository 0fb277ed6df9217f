// The maze (maze.hpp): the shipped layout, the parser's errors, the environment's dynamics
// and the exact goal rate.
#include <catch2/catch.hpp>

#include <deque>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "chorus/environment.hpp"
#include "chorus/maze.hpp"
#include "chorus/policy.hpp"
#include "chorus/tabular.hpp"

using namespace chorus;

namespace {

const std::string kMazePath = std::string(CHORUS_SOURCE_DIR) + "/deploy/envs/kimura24.maze";

std::string read_text(const std::string& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string join_lines(const std::vector<std::string>& lines) {
  std::string text;
  for (const auto& l : lines) text += l + "\n";
  return text;
}

/// The shipped maze text with 1-based line `n` replaced by `replacement`.
std::string with_line(std::size_t n, const std::string& replacement) {
  auto lines = split_lines(read_text(kMazePath));
  REQUIRE(n >= 1);
  REQUIRE(n <= lines.size());
  lines[n - 1] = replacement;
  return join_lines(lines);
}

/// Message of the InputError that parsing `text` as `source` throws ("" when none is thrown).
std::string parse_error(const std::string& text, const std::string& source = "bad.maze") {
  try {
    MazeLayout::parse(text, source);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

bool starts_with(const std::string& s, const std::string& prefix) { return s.compare(0, prefix.size(), prefix) == 0; }

/// State next to s in direction a on the 6x4 grid, or -1 off the grid.
int neighbor(int s, std::size_t a) {
  const int r = s / 6, c = s % 6;
  switch (a) {
    case kNorth: return r > 0 ? s - 6 : -1;
    case kEast: return c < 5 ? s + 1 : -1;
    case kSouth: return r < 3 ? s + 6 : -1;
    default: return c > 0 ? s - 1 : -1;
  }
}

/// The open passages of kimura24.maze, read off the drawing by hand.
const std::set<std::pair<int, int>>& open_passages() {
  static const std::set<std::pair<int, int>> open = {
      // east-west
      {0, 1}, {1, 2}, {2, 3}, {3, 4}, {6, 7}, {9, 10}, {10, 11}, {12, 13}, {13, 14}, {15, 16}, {18, 19}, {19, 20},
      {20, 21},
      // north-south
      {1, 7}, {2, 8}, {3, 9}, {5, 11}, {6, 12}, {8, 14}, {11, 17}, {13, 19}, {15, 21}, {16, 22}, {17, 23}};
  return open;
}

bool passage_open(int s, std::size_t a) {
  const int n = neighbor(s, a);
  if (n < 0) return false;
  return open_passages().count({std::min(s, n), std::max(s, n)}) > 0;
}

/// Shortest distances (in moves) from every state to `target`, over moves that change state.
std::vector<int> distances_to(const MazeLayout& layout, std::size_t target) {
  std::vector<int> dist(layout.num_states(), -1);
  std::deque<std::size_t> queue = {target};
  dist[target] = 0;
  while (!queue.empty()) {
    const std::size_t u = queue.front();
    queue.pop_front();
    for (std::size_t v = 0; v < layout.num_states(); ++v)
      for (std::size_t a = 0; a < 4; ++a)
        if (dist[v] < 0 && layout.move(v, a) == u && v != u) {
          dist[v] = dist[u] + 1;
          queue.push_back(v);
        }
  }
  return dist;
}

/// Walks `env` to `target` along shortest paths (re-planning if a goal event jumps it).
void walk_to(MazeEnvironment& env, std::size_t target) {
  const auto dist = distances_to(env.layout(), target);
  std::vector<double> rewards(env.shape().reward_names.size());
  for (int guard = 0; env.state() != target; ++guard) {
    REQUIRE(guard < 1000);
    const std::size_t s = env.state();
    REQUIRE(dist[s] > 0);
    for (std::size_t a = 0; a < 4; ++a) {
      const std::size_t next = env.layout().move(s, a);
      if (next != s && dist[next] == dist[s] - 1) {
        const double action = static_cast<double>(a);
        env.step(&action, rewards.data());
        break;
      }
    }
  }
}

std::vector<double> step_env(MazeEnvironment& env, std::size_t a) {
  std::vector<double> rewards(env.shape().reward_names.size(), -1.0);
  const double action = static_cast<double>(a);
  env.step(&action, rewards.data());
  return rewards;
}

/// θ that takes a shortest path to `task`'s goal state, then its goal action, with weight w.
std::vector<double> greedy_theta(const MazeLayout& layout, std::size_t task, double w) {
  std::vector<double> theta(layout.num_states() * 4, 0.0);
  const MazeGoal* goal = nullptr;
  for (const auto& g : layout.goals)
    if (g.task == task) goal = &g;
  REQUIRE(goal != nullptr);
  const auto dist = distances_to(layout, goal->state);
  for (std::size_t s = 0; s < layout.num_states(); ++s) {
    if (s == goal->state) {
      theta[s * 4 + goal->action] = w;
      continue;
    }
    for (std::size_t a = 0; a < 4; ++a)
      if (layout.move(s, a) != s && dist[layout.move(s, a)] == dist[s] - 1) {
        theta[s * 4 + a] = w;
        break;
      }
  }
  return theta;
}

}  // namespace

TEST_CASE("The shipped maze: 24 states, 4 tasks, goals as listed", "[maze]") {
  const MazeLayout m = MazeLayout::load(kMazePath);
  CHECK(m.rows == 4);
  CHECK(m.cols == 6);
  CHECK(m.num_states() == 24);
  CHECK(m.num_tasks == 4);
  CHECK(m.text == read_text(kMazePath));
  REQUIRE(m.goals.size() == 4);
  const MazeGoal expected[] = {{0, 19, kSouth}, {1, 22, kEast}, {2, 4, kEast}, {3, 6, kNorth}};
  for (std::size_t i = 0; i < 4; ++i) {
    CHECK(m.goals[i].task == expected[i].task);
    CHECK(m.goals[i].state == expected[i].state);
    CHECK(m.goals[i].action == expected[i].action);
  }
  int goal_events = 0;
  for (std::size_t s = 0; s < 24; ++s)
    for (std::size_t a = 0; a < 4; ++a) goal_events += m.goal_task(s, a) >= 0;
  CHECK(goal_events == 4);
  CHECK(m.goal_task(19, kSouth) == 0);
  CHECK(m.goal_task(22, kEast) == 1);
  CHECK(m.goal_task(4, kEast) == 2);
  CHECK(m.goal_task(6, kNorth) == 3);
  CHECK(m.goal_task(19, kNorth) == -1);
  CHECK(m.goal_task(6, kSouth) == -1);
}

TEST_CASE("The shipped maze: walls as drawn", "[maze]") {
  const MazeLayout m = MazeLayout::load(kMazePath);
  REQUIRE(m.wall.size() == 24);
  // Spot checks, then every wall against the hand reading of the drawing.
  CHECK(m.wall[0][kWest]);
  CHECK(m.wall[0][kNorth]);
  CHECK(m.wall[0][kSouth]);
  CHECK_FALSE(m.wall[0][kEast]);
  CHECK(m.wall[4][kEast]);
  CHECK(m.wall[4][kSouth]);
  CHECK_FALSE(m.wall[6][kSouth]);
  CHECK(m.wall[7][kEast]);
  CHECK(m.wall[22][kEast]);
  CHECK(m.wall[22][kWest]);
  CHECK_FALSE(m.wall[22][kNorth]);
  CHECK(m.wall[19][kSouth]);
  CHECK_FALSE(m.wall[19][kNorth]);
  for (int s = 0; s < 24; ++s)
    for (std::size_t a = 0; a < 4; ++a) {
      INFO("state " << s << " direction " << a);
      CHECK(m.wall[s][a] == !passage_open(s, a));
      const std::size_t expected = passage_open(s, a) ? static_cast<std::size_t>(neighbor(s, a)) : s;
      CHECK(m.move(s, a) == expected);
    }
}

TEST_CASE("MazeLayout::parse errors name SOURCE:LINE", "[maze]") {
  REQUIRE(parse_error(read_text(kMazePath)).empty());
  struct Case {
    const char* what;
    std::string text;
    int line;  // 0: any line
  };
  const Case cases[] = {
      {"ragged line", with_line(4, "| 6   7 | 8 | 9  10  11"), 4},
      {"missing cell number", with_line(6, "|12  13  14 |    16 |17 |"), 6},
      {"duplicate state", with_line(6, "|12  13  14 |15  15 |17 |"), 6},
      {"goal on an unknown state", with_line(10, "goal 0 24 S"), 10},
      {"goal on a non-number state", with_line(10, "goal 0 x S"), 10},
      {"goal with unknown direction", with_line(11, "goal 1 22 X"), 11},
      {"goal line missing a field", with_line(12, "goal 2 4"), 12},
      {"task numbers with a gap", with_line(12, "goal 5 4 E"), 0},
      {"no goals", join_lines({"+---+---+", "| 0   1 |", "+---+---+"}), 0},
      {"empty text", "", 0},
  };
  for (const Case& c : cases) {
    INFO(c.what);
    const std::string msg = parse_error(c.text);
    INFO("message: " << msg);
    REQUIRE_FALSE(msg.empty());
    CHECK(starts_with(msg, "bad.maze:"));
    if (c.line > 0) {
      CHECK(starts_with(msg, "bad.maze:" + std::to_string(c.line) + ": "));
    } else {
      // Some line number, then the explanation.
      const auto colon = msg.find(':', 9);
      REQUIRE(colon != std::string::npos);
      const std::string number = msg.substr(9, colon - 9);
      CHECK_FALSE(number.empty());
      CHECK(number.find_first_not_of("0123456789") == std::string::npos);
      CHECK(msg.size() > colon + 2);
    }
  }
  // Comment lines after the drawing are accepted.
  CHECK(parse_error(read_text(kMazePath) + "# a comment\n").empty());
}

TEST_CASE("MazeLayout::load of an unreadable file names the path", "[maze]") {
  const std::string path = "/nonexistent-chorus-dir/no.maze";
  try {
    MazeLayout::load(path);
    FAIL("no error for an unreadable file");
  } catch (const InputError& e) {
    CHECK(std::string(e.what()).find(path) != std::string::npos);
  }
  CHECK_THROWS_AS(MazeLayout::load(std::string(CHORUS_SOURCE_DIR)), InputError);  // a directory
}

TEST_CASE("MazeEnvironment: shape, walls, goal events and jumps", "[maze]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  MazeEnvironment env(layout, 5);
  const EnvShape& shape = env.shape();
  CHECK(shape.name == "maze");
  CHECK(shape.observation_dim == 1);
  CHECK(shape.num_states == 24);
  CHECK(shape.action_dim == 1);
  CHECK(shape.num_actions == 4);
  CHECK(shape.discrete_actions());
  CHECK(shape.reward_names == std::vector<std::string>{"goal0", "goal1", "goal2", "goal3"});
  CHECK(env.config_text() == layout.text);
  CHECK(env.observation()[0] == static_cast<double>(env.state()));

  SECTION("moving into a wall keeps the state and gives nothing") {
    walk_to(env, 0);
    CHECK(step_env(env, kWest) == std::vector<double>(4, 0.0));
    CHECK(env.state() == 0);
    CHECK(step_env(env, kNorth) == std::vector<double>(4, 0.0));
    CHECK(env.state() == 0);
    CHECK(step_env(env, kEast) == std::vector<double>(4, 0.0));
    CHECK(env.state() == 1);
    CHECK(env.observation()[0] == 1.0);
    walk_to(env, 7);
    step_env(env, kEast);  // wall between 7 and 8
    CHECK(env.state() == 7);
  }
  SECTION("a goal event pays its task only") {
    const std::pair<std::size_t, std::size_t> goals[] = {{19, kSouth}, {22, kEast}, {4, kEast}, {6, kNorth}};
    for (std::size_t task = 0; task < 4; ++task) {
      walk_to(env, goals[task].first);
      std::vector<double> expected(4, 0.0);
      expected[task] = kGoalReward;
      CHECK(step_env(env, goals[task].second) == expected);
    }
  }
  SECTION("after a goal event the agent jumps to a uniformly random state") {
    const int n = 4800;
    std::vector<int> landed(24, 0);
    for (int i = 0; i < n; ++i) {
      walk_to(env, 6);
      const auto r = step_env(env, kNorth);
      REQUIRE(r[3] == kGoalReward);
      ++landed[env.state()];
    }
    const double p = 1.0 / 24;
    for (std::size_t s = 0; s < 24; ++s) {
      INFO("state " << s);
      CHECK(std::abs(landed[s] - n * p) < 5.0 * std::sqrt(n * p * (1 - p)));
    }
  }
}

TEST_CASE("MazeEnvironment: seeded start state and dynamics", "[maze]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  // The start state is uniform over seeds.
  const int n = 4800;
  std::vector<int> start(24, 0);
  for (int seed = 0; seed < n; ++seed) ++start[MazeEnvironment(layout, static_cast<std::uint64_t>(seed)).state()];
  const double p = 1.0 / 24;
  for (std::size_t s = 0; s < 24; ++s) CHECK(std::abs(start[s] - n * p) < 5.0 * std::sqrt(n * p * (1 - p)));
  // Same seed, same actions: the same trajectory.
  MazeEnvironment a(layout, 99), b(layout, 99);
  Rng rng(3);
  for (int t = 0; t < 5000; ++t) {
    const std::size_t act = rng.uniform_int(4);
    const auto ra = step_env(a, act), rb = step_env(b, act);
    REQUIRE(ra == rb);
    REQUIRE(a.state() == b.state());
  }
}

TEST_CASE("maze_mdp is the maze's model", "[maze]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  const TabularMdp mdp = maze_mdp(layout);
  CHECK_NOTHROW(mdp.check());
  REQUIRE(mdp.num_states == 24);
  REQUIRE(mdp.num_actions == 4);
  REQUIRE(mdp.num_rewards == 4);
  for (std::size_t s = 0; s < 24; ++s)
    for (std::size_t a = 0; a < 4; ++a) {
      INFO("state " << s << " action " << a);
      std::vector<double> next(24, 0.0);
      for (const auto& o : mdp.outcomes[s * 4 + a]) next[o.next_state] += o.probability;
      const int task = layout.goal_task(s, a);
      for (std::size_t k = 0; k < 4; ++k)
        CHECK(mdp.rewards[(s * 4 + a) * 4 + k] == (static_cast<int>(k) == task ? kGoalReward : 0.0));
      for (std::size_t j = 0; j < 24; ++j) {
        const double expected = task >= 0 ? 1.0 / 24 : (j == layout.move(s, a) ? 1.0 : 0.0);
        CHECK(next[j] == Approx(expected).margin(1e-14));
      }
    }
}

TEST_CASE("exact_goal_rate: uniform policy and greedy policies", "[maze]") {
  const MazeLayout layout = MazeLayout::load(kMazePath);
  const TabularMdp mdp = maze_mdp(layout);
  TabularSoftmaxPolicy policy(24, 4);
  const auto uniform = softmax_table(policy, policy.initial_params().data());
  std::vector<double> rate(4);
  double total = 0.0;
  for (std::size_t k = 0; k < 4; ++k) {
    rate[k] = exact_goal_rate(layout, mdp, uniform, k);
    INFO("task " << k << " uniform rate " << rate[k]);
    // At most one goal per step; each goal state is visited with probability ~1/24 and its
    // goal action taken with probability 1/4: a rate of order 1000/96 ≈ 10.
    CHECK(rate[k] > 1.0);
    CHECK(rate[k] < 50.0);
    total += rate[k];
  }
  CHECK(total < 1000.0);
  // docs/maze.md: task 1 (goal1) is the rarest goal under a random policy, deep in the maze.
  for (std::size_t k : {0u, 2u, 3u}) CHECK(rate[1] < rate[k]);

  for (std::size_t k = 0; k < 4; ++k) {
    // A (practically) deterministic shortest-path policy: after each jump to a uniform state s
    // it needs dist(s) moves and the goal action, so by renewal the rate is
    // 1000 / (1 + mean_s dist(s)).
    const auto theta = greedy_theta(layout, k, 40.0);
    const double greedy = exact_goal_rate(layout, mdp, softmax_table(policy, theta.data()), k);
    const auto dist = distances_to(layout, layout.goals[k].state);
    double mean_dist = 0.0;
    for (int d : dist) {
      REQUIRE(d >= 0);
      mean_dist += d / 24.0;
    }
    INFO("task " << k << " greedy rate " << greedy << " uniform " << rate[k]);
    CHECK(greedy == Approx(1000.0 / (1.0 + mean_dist)).epsilon(1e-6));
    CHECK(greedy > 5.0 * rate[k]);
    CHECK(optimal_goal_rate(layout, k) >= greedy - 1e-9);  // no policy beats the optimum
    // Other tasks' goals are never reached by it.
    for (std::size_t j = 0; j < 4; ++j)
      if (j != k) CHECK(exact_goal_rate(layout, mdp, softmax_table(policy, theta.data()), j) < 1e-9);
  }
}

TEST_CASE("open_maze_text: the parser reads T goal tasks on an open square grid", "[maze]") {
  for (const std::size_t tasks : {1, 4, 16, 17, 64, 256, 961}) {
    const MazeLayout maze = MazeLayout::parse(open_maze_text(tasks), "open");
    std::size_t side = 4;
    while (side * side < tasks) ++side;
    CHECK(maze.rows == side);
    CHECK(maze.cols == side);
    REQUIRE(maze.num_tasks == tasks);
    REQUIRE(maze.goals.size() == tasks);
    std::size_t inner_walls = 0, outer_walls = 0;
    for (std::size_t s = 0; s < maze.num_states(); ++s)
      for (std::size_t a = 0; a < 4; ++a) {
        const bool edge = (a == kNorth && s < side) || (a == kSouth && s >= side * (side - 1)) ||
                          (a == kWest && s % side == 0) || (a == kEast && s % side == side - 1);
        if (maze.wall[s][a]) (edge ? outer_walls : inner_walls) += 1;
        else CHECK_FALSE(edge);
      }
    CHECK(inner_walls == 0);
    CHECK(outer_walls == 4 * side);
    for (std::size_t k = 0; k < tasks; ++k) CHECK(maze.goal_task(k, kNorth) == static_cast<int>(k));
  }
  CHECK_THROWS_WITH(open_maze_text(0), Catch::Contains("0 goal tasks") && Catch::Contains("1..961"));
  CHECK_THROWS_WITH(open_maze_text(962), Catch::Contains("962 goal tasks"));
}
