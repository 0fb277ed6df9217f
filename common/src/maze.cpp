#include "chorus/maze.hpp"

#include <fstream>
#include <map>
#include <sstream>

namespace chorus {
namespace {

constexpr std::size_t kCellWidth = 4;  // "+---" / "| 0 " per cell

std::string rstrip(const std::string& line) {
  std::size_t end = line.find_last_not_of(" \t\r");
  return end == std::string::npos ? std::string() : line.substr(0, end + 1);
}

std::string trim(const std::string& text) {
  const std::size_t begin = text.find_first_not_of(' ');
  if (begin == std::string::npos) return {};
  return text.substr(begin, text.find_last_not_of(' ') - begin + 1);
}

/// Collects "SOURCE:LINE: message" errors.
struct Located {
  const std::string& source;
  [[noreturn]] void fail(std::size_t line, const std::string& message) const {
    throw InputError(source + ":" + std::to_string(line) + ": " + message);
  }
};

int direction_index(const std::string& dir) {
  if (dir == "N") return kNorth;
  if (dir == "E") return kEast;
  if (dir == "S") return kSouth;
  if (dir == "W") return kWest;
  return -1;
}

bool parse_index(const std::string& text, std::size_t& value) {
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos || text.size() > 9) return false;
  value = static_cast<std::size_t>(std::stoul(text));
  return true;
}

}  // namespace

std::size_t MazeLayout::move(std::size_t state, std::size_t action) const {
  if (wall[state][action]) return state;
  switch (action) {
    case kNorth: return state - cols;
    case kSouth: return state + cols;
    case kEast: return state + 1;
    default: return state - 1;
  }
}

int MazeLayout::goal_task(std::size_t state, std::size_t action) const { return goal_of[state * 4 + action]; }

namespace {

/// `text`'s lines, trailing blanks removed.
std::vector<std::string> split_lines(const std::string& text) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) lines.push_back(rstrip(line));
  return lines;
}

/// Where the drawing is: lines [first, end), each `width` characters.
struct Drawing {
  std::size_t first = 0;
  std::size_t end = 0;
  std::size_t width = 0;
};

/// The drawing: the leading run of lines that start with '+' or '|', checked for shape.
Drawing find_drawing(const std::vector<std::string>& lines, const Located& at) {
  Drawing d;
  while (d.first < lines.size() && lines[d.first].empty()) ++d.first;
  d.end = d.first;
  while (d.end < lines.size() && !lines[d.end].empty() && (lines[d.end][0] == '+' || lines[d.end][0] == '|')) ++d.end;
  if (d.end == d.first) at.fail(d.first + 1, "expected the maze drawing (a line starting with '+')");
  d.width = lines[d.first].size();
  if (d.width < kCellWidth + 1 || (d.width - 1) % kCellWidth != 0)
    at.fail(d.first + 1, "drawing line has " + std::to_string(d.width) + " characters (expected 4 per cell plus 1)");
  for (std::size_t i = d.first; i < d.end; ++i)
    if (lines[i].size() != d.width)
      at.fail(i + 1, "ragged drawing: line has " + std::to_string(lines[i].size()) + " characters, the first has " +
                         std::to_string(d.width));
  const std::size_t drawing_lines = d.end - d.first;
  if (drawing_lines < 3 || drawing_lines % 2 == 0)
    at.fail(d.end, "drawing must alternate border and cell lines, starting and ending with a border");
  return d;
}

/// The border lines: north and south walls of every cell.
void parse_borders(const std::vector<std::string>& lines, const Drawing& d, const MazeLayout& maze,
                   std::vector<std::array<bool, 4>>& wall_at, const Located& at) {
  const std::size_t first = d.first, width = d.width;
  for (std::size_t r = 0; r <= maze.rows; ++r) {
    const std::size_t line_no = first + 2 * r;
    const std::string& border = lines[line_no];
    for (std::size_t c = 0; c < maze.cols; ++c) {
      if (border[kCellWidth * c] != '+') at.fail(line_no + 1, "expected '+' at column " + std::to_string(kCellWidth * c + 1));
      const std::string segment = border.substr(kCellWidth * c + 1, 3);
      bool is_wall;
      if (segment == "---")
        is_wall = true;
      else if (segment == "   ")
        is_wall = false;
      else
        at.fail(line_no + 1, "border segment '" + segment + "' (expected '---' or three spaces)");
      if ((r == 0 || r == maze.rows) && !is_wall) at.fail(line_no + 1, "the outer boundary must be closed");
      if (r > 0) wall_at[(r - 1) * maze.cols + c][kSouth] = is_wall;
      if (r < maze.rows) wall_at[r * maze.cols + c][kNorth] = is_wall;
    }
    if (border[width - 1] != '+') at.fail(line_no + 1, "expected '+' at the end of the border line");
  }
}

/// The cell lines: east and west walls, and the state number of every cell (row-major).
void parse_cell_rows(const std::vector<std::string>& lines, const Drawing& d, const MazeLayout& maze,
                     std::vector<std::array<bool, 4>>& wall_at, const Located& at) {
  const std::size_t first = d.first, num_states = maze.rows * maze.cols;
  std::vector<std::size_t> state_at(num_states, 0);
  std::vector<std::size_t> defined_line(num_states, 0);  // by state number
  for (std::size_t r = 0; r < maze.rows; ++r) {
    const std::size_t line_no = first + 2 * r + 1;
    const std::string& row = lines[line_no];
    for (std::size_t c = 0; c <= maze.cols; ++c) {
      const char ch = row[kCellWidth * c];
      if (ch != '|' && ch != ' ')
        at.fail(line_no + 1, std::string("unexpected '") + ch + "' at column " + std::to_string(kCellWidth * c + 1) +
                                 " (expected '|' or a space)");
      const bool is_wall = ch == '|';
      if ((c == 0 || c == maze.cols) && !is_wall) at.fail(line_no + 1, "the outer boundary must be closed");
      if (c > 0) wall_at[r * maze.cols + c - 1][kEast] = is_wall;
      if (c < maze.cols) wall_at[r * maze.cols + c][kWest] = is_wall;
    }
    for (std::size_t c = 0; c < maze.cols; ++c) {
      const std::string cell = trim(row.substr(kCellWidth * c + 1, 3));
      std::size_t number;
      if (cell.empty()) at.fail(line_no + 1, "missing cell number in row " + std::to_string(r) + ", column " + std::to_string(c));
      if (!parse_index(cell, number) || number >= num_states)
        at.fail(line_no + 1, "cell number '" + cell + "' is not a state in 0.." + std::to_string(num_states - 1));
      if (defined_line[number] != 0)
        at.fail(line_no + 1, "duplicate state " + cell + " (already on line " + std::to_string(defined_line[number]) + ")");
      defined_line[number] = line_no + 1;
      state_at[r * maze.cols + c] = number;
    }
  }
  // Walls by state number (a permutation of grid positions); moves are stored on grid positions,
  // so the layout keeps row-major numbering: refuse anything else rather than guess.
  for (std::size_t pos = 0; pos < num_states; ++pos)
    if (state_at[pos] != pos)
      at.fail(first + 2 * (pos / maze.cols) + 2,
              "cell " + std::to_string(state_at[pos]) + " is out of row-major order (expected " + std::to_string(pos) + ")");
}

/// The goal lines after the drawing (from line index `end`): goal_of, goals, num_tasks.
void parse_goals(const std::vector<std::string>& lines, std::size_t end, MazeLayout& maze, const Located& at) {
  const std::size_t num_states = maze.rows * maze.cols;
  maze.goal_of.assign(num_states * 4, -1);
  std::map<std::size_t, std::size_t> task_line;
  for (std::size_t i = end; i < lines.size(); ++i) {
    const std::string line = trim(lines[i]);
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string keyword, task_text, state_text, dir_text, extra;
    words >> keyword >> task_text >> state_text >> dir_text;
    if (keyword != "goal") at.fail(i + 1, "unexpected line '" + line + "' (expected 'goal TASK STATE DIR')");
    if (dir_text.empty() || (words >> extra)) at.fail(i + 1, "expected 'goal TASK STATE DIR', got '" + line + "'");
    MazeGoal goal{};
    if (!parse_index(task_text, goal.task)) at.fail(i + 1, "task '" + task_text + "' is not a task number");
    if (!parse_index(state_text, goal.state) || goal.state >= num_states)
      at.fail(i + 1, "goal on unknown state '" + state_text + "' (states are 0.." + std::to_string(num_states - 1) + ")");
    const int dir = direction_index(dir_text);
    if (dir < 0) at.fail(i + 1, "unknown direction '" + dir_text + "' (expected N, E, S or W)");
    goal.action = static_cast<std::size_t>(dir);
    int& slot = maze.goal_of[goal.state * 4 + goal.action];
    if (slot >= 0) at.fail(i + 1, "duplicate goal event at state " + state_text + " " + dir_text);
    slot = static_cast<int>(goal.task);
    task_line.emplace(goal.task, i + 1);
    maze.goals.push_back(goal);
  }
  if (maze.goals.empty()) at.fail(lines.size(), "no goal lines (expected 'goal TASK STATE DIR')");
  maze.num_tasks = task_line.rbegin()->first + 1;
  for (std::size_t t = 0; t < maze.num_tasks; ++t)
    if (!task_line.count(t))
      at.fail(task_line.rbegin()->second,
              "tasks must be numbered 0.." + std::to_string(maze.num_tasks - 1) + " without gaps: task " +
                  std::to_string(t) + " has no goal");
}

}  // namespace

MazeLayout MazeLayout::parse(const std::string& text, const std::string& source) {
  const Located at{source};
  const std::vector<std::string> lines = split_lines(text);
  const Drawing drawing = find_drawing(lines, at);
  MazeLayout maze;
  maze.text = text;
  maze.cols = (drawing.width - 1) / kCellWidth;
  maze.rows = (drawing.end - drawing.first) / 2;
  std::vector<std::array<bool, 4>> wall_at(maze.rows * maze.cols, {false, false, false, false});
  parse_borders(lines, drawing, maze, wall_at, at);
  parse_cell_rows(lines, drawing, maze, wall_at, at);
  maze.wall = wall_at;
  parse_goals(lines, drawing.end, maze, at);
  return maze;
}

MazeLayout MazeLayout::load(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw InputError(path + ":0: cannot read the maze file");
  std::ostringstream text;
  text << in.rdbuf();
  if (in.bad()) throw InputError(path + ":0: cannot read the maze file");
  return parse(text.str(), path);
}

std::string open_maze_text(std::size_t tasks) {
  if (tasks < 1 || tasks > kMaxOpenMazeTasks)
    throw InputError("an open maze of " + std::to_string(tasks) + " goal tasks (expected 1.." +
                     std::to_string(kMaxOpenMazeTasks) + ")");
  std::size_t side = 4;
  while (side * side < tasks) ++side;
  std::ostringstream text;
  for (std::size_t r = 0; r <= side; ++r) {
    const bool outer = r == 0 || r == side;
    text << '+';
    for (std::size_t c = 0; c < side; ++c) text << (outer ? "---" : "   ") << '+';
    text << '\n';
    if (r == side) break;
    text << '|';
    for (std::size_t c = 0; c < side; ++c) {
      std::string number = std::to_string(r * side + c);
      number.resize(kCellWidth - 1, ' ');
      text << number << (c + 1 == side ? '|' : ' ');
    }
    text << '\n';
  }
  text << "# " << side << " x " << side << " = " << side * side << " states, " << tasks
       << " tasks (open_maze_text).\n";
  for (std::size_t k = 0; k < tasks; ++k) text << "goal " << k << ' ' << k << " N\n";
  return text.str();
}

MazeEnvironment::MazeEnvironment(MazeLayout layout, std::uint64_t seed) : layout_(std::move(layout)), rng_(seed) {
  shape_.name = "maze";
  shape_.observation_dim = 1;
  shape_.num_states = layout_.num_states();
  shape_.action_dim = 1;
  shape_.num_actions = 4;
  for (std::size_t t = 0; t < layout_.num_tasks; ++t) shape_.reward_names.push_back("goal" + std::to_string(t));
  shape_.signal_names = maze_signal_names();
  state_ = rng_.uniform_int(layout_.num_states());
  observation_ = static_cast<double>(state_);
}

namespace {

/// The signals of choosing `action` in `state`, all but next_state (known after the move).
void step_signals(const MazeLayout& layout, std::size_t state, std::size_t action, double* signals) {
  const int task = layout.goal_task(state, action);
  signals[0] = static_cast<double>(state);
  signals[1] = static_cast<double>(action);
  signals[3] = static_cast<double>(task);
  signals[4] = task < 0 && layout.wall[state][action] ? 1.0 : 0.0;
}

}  // namespace

void MazeEnvironment::step(const double* action, double* rewards) {
  const auto a = static_cast<std::size_t>(action[0]);
  std::fill(rewards, rewards + layout_.num_tasks, 0.0);
  const int task = layout_.goal_task(state_, a);
  step_signals(layout_, state_, a, signals_.data());
  if (task >= 0) {
    rewards[task] = kGoalReward;
    state_ = rng_.uniform_int(layout_.num_states());
  } else {
    state_ = layout_.move(state_, a);
  }
  observation_ = static_cast<double>(state_);
  signals_[2] = observation_;
}

const std::vector<std::string>& maze_signal_names() {
  static const std::vector<std::string> names{"state", "action", "next_state", "goal", "wall"};
  return names;
}

std::vector<TaskExpression> maze_task_expressions(const MazeLayout& layout) {
  std::vector<TaskExpression> tasks;
  for (std::size_t t = 0; t < layout.num_tasks; ++t) {
    std::string events;
    for (const MazeGoal& goal : layout.goals)
      if (goal.task == t)
        events += std::string(events.empty() ? "" : " || ") + "(state == " + std::to_string(goal.state) +
                  " && action == " + std::to_string(goal.action) + ")";
    tasks.push_back({"goal" + std::to_string(t), std::to_string(static_cast<int>(kGoalReward)) + " * (" + events + ")"});
  }
  return tasks;
}

TabularMdp maze_expression_mdp(const MazeLayout& layout, RewardExpression& reward) {
  TabularMdp mdp = maze_mdp(layout);
  mdp.num_rewards = 1;
  mdp.rewards.assign(mdp.num_states * 4, 0.0);
  std::array<double, 5> signals{};
  for (std::size_t s = 0; s < mdp.num_states; ++s)
    for (std::size_t a = 0; a < 4; ++a) {
      step_signals(layout, s, a, signals.data());
      double expected = 0.0;
      for (const auto& outcome : mdp.outcomes[s * 4 + a]) {
        signals[2] = static_cast<double>(outcome.next_state);
        expected += outcome.probability * reward.evaluate(signals.data());
      }
      mdp.rewards[s * 4 + a] = expected;
    }
  return mdp;
}

TabularMdp maze_mdp(const MazeLayout& layout) {
  TabularMdp mdp;
  const std::size_t states = layout.num_states();
  mdp.num_states = states;
  mdp.num_actions = 4;
  mdp.num_rewards = layout.num_tasks;
  mdp.outcomes.resize(states * 4);
  mdp.rewards.assign(states * 4 * layout.num_tasks, 0.0);
  const double uniform = 1.0 / static_cast<double>(states);
  for (std::size_t s = 0; s < states; ++s) {
    for (std::size_t a = 0; a < 4; ++a) {
      auto& out = mdp.outcomes[s * 4 + a];
      const int task = layout.goal_task(s, a);
      if (task >= 0) {
        for (std::size_t next = 0; next < states; ++next) out.push_back({next, uniform});
        mdp.rewards[(s * 4 + a) * layout.num_tasks + static_cast<std::size_t>(task)] = kGoalReward;
      } else {
        out.push_back({layout.move(s, a), 1.0});
      }
    }
  }
  return mdp;
}

double exact_goal_rate(const MazeLayout& layout, const TabularMdp& mdp, const std::vector<double>& pi,
                       std::size_t task) {
  const std::vector<double> d = stationary_distribution(mdp, pi);
  double rate = 0.0;
  for (const MazeGoal& goal : layout.goals)
    if (goal.task == task) rate += d[goal.state] * pi[goal.state * 4 + goal.action];
  return 1000.0 * rate;
}

double optimal_goal_rate(const MazeLayout& layout, std::size_t task) {
  return 1000.0 * optimal_average_reward(maze_mdp(layout), task) / kGoalReward;
}

}  // namespace chorus
