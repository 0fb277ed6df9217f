// The Python environment's row of the environment table: an environment that lives in its
// chorus.serve_actor process. Learners know it from its description only: its shapes, the
// policy its spaces call for, and an estimate of the metric from the stream.
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "chorus/linear_gaussian_policy.hpp"
#include "chorus/linear_policy.hpp"
#include "chorus/python_env.hpp"
#include "chorus/tabular.hpp"

namespace chorus {
namespace {

constexpr std::size_t kMaxPythonActions = 64;  // the softmax policies' bound
constexpr std::size_t kMaxBoxDim = 4096;       // a Box observation's length, at most

const char* const kSupported =
    "chorus learners support a Discrete observation (a state index) or a Box observation of shape (D,) (a feature "
    "vector), with Discrete actions (softmax policies) or Box actions of shape (M,) with finite bounds "
    "(a linear-Gaussian policy)";

const nlohmann::json& space_of(const nlohmann::json& description, const char* space) {
  const auto it = description.find(space);
  if (it == description.end() || !it->is_object() || (!it->contains("discrete") && !it->contains("box")))
    throw InputError(std::string(space) + "_space " + (it == description.end() ? std::string("missing") : it->dump()) +
                     ": " + kSupported);
  return *it;
}

/// The length of a flat Box {"box": [D]} of `space`, at most `max_dim` (`letter` names it).
std::size_t box_length(const nlohmann::json& box, const char* space, const char* letter, std::size_t max_dim) {
  const nlohmann::json& dims = box.at("box");
  if (!dims.is_array() || dims.size() != 1 || !dims[0].is_number_unsigned() || dims[0].get<std::size_t>() == 0 ||
      dims[0].get<std::size_t>() > max_dim)
    throw InputError(std::string(space) + "_space Box of shape " + dims.dump() + ": expected a flat vector, shape (" +
                     letter + ",) with " + letter + " in [1, " + std::to_string(max_dim) + "]");
  return dims[0].get<std::size_t>();
}

/// The bounds of a Box action {"box": [M], "low": [M numbers], "high": [M numbers]}: finite, low < high.
ActionBox action_bounds(const nlohmann::json& box) {
  const std::size_t m = box_length(box, "action", "M", LinearGaussianPolicy::kMaxActionDim);
  const std::string space = "action_space Box of shape [" + std::to_string(m) + "]";
  ActionBox bounds;
  for (const char* side : {"low", "high"}) {
    const auto it = box.find(side);
    std::vector<double>& values = side[0] == 'l' ? bounds.low : bounds.high;
    if (it == box.end() || !it->is_array() || it->size() != m ||
        !std::all_of(it->begin(), it->end(), [](const nlohmann::json& v) { return v.is_number(); }))
      throw InputError(space + " has " + side + " " + (it == box.end() ? std::string("missing") : it->dump()) +
                       ": continuous actions need finite bounds, " + std::to_string(m) + " numbers in low and in high");
    for (const nlohmann::json& v : *it) values.push_back(v.get<double>());
  }
  for (std::size_t i = 0; i < m; ++i)
    if (!std::isfinite(bounds.low[i]) || !std::isfinite(bounds.high[i]) || !(bounds.low[i] < bounds.high[i]))
      throw InputError(space + ": bounds of dimension " + std::to_string(i) + " are low " + std::to_string(bounds.low[i]) +
                       ", high " + std::to_string(bounds.high[i]) + ": expected finite bounds with low < high");
  return bounds;
}

/// The description parsed as a JSON object.
nlohmann::json parse_description(const std::string& config_text) {
  nlohmann::json d;
  try {
    d = nlohmann::json::parse(config_text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("Python environment description is not JSON: ") + e.what());
  }
  if (!d.is_object()) throw InputError("Python environment description " + d.dump() + " is not a JSON object");
  return d;
}

std::size_t discrete_size(const nlohmann::json& description, const char* space) {
  const nlohmann::json& n = space_of(description, space).at("discrete");
  if (!n.is_number_unsigned() || n.get<std::size_t>() == 0)
    throw InputError(std::string(space) + "_space Discrete(" + n.dump() + "): the size must be an integer >= 1");
  return n.get<std::size_t>();
}

std::string load_python_config(const EnvOptions&) {
  throw InputError("--env python: a Python environment is served by chorus.serve_actor(env, ...) in its own "
                   "process; it cannot be built from the command line");
}

std::unique_ptr<Environment> make_python_environment(const std::string& config_text, std::uint64_t) {
  throw InputError("the Python environment '" + python_env_shape(config_text).name +
                   "' runs only in its chorus.serve_actor process and cannot be simulated here");
}

std::unique_ptr<Policy> make_python_policy(const std::string& config_text) {
  const EnvShape shape = python_env_shape(config_text);
  if (!shape.discrete_actions())
    return std::make_unique<LinearGaussianPolicy>(shape.observation_dim, shape.num_states, python_action_box(config_text));
  if (shape.num_states == 0) return std::make_unique<LinearSoftmaxPolicy>(shape.observation_dim, shape.num_actions);
  return std::make_unique<TabularSoftmaxPolicy>(shape.num_states, shape.num_actions);
}

std::unique_ptr<Evaluator> make_python_evaluator(const std::string& config_text, const Policy& policy,
                                                 const EvalOptions& options) {
  return std::make_unique<WisEstimator>(policy, python_env_shape(config_text),
                                        static_cast<std::size_t>(options.rollout_steps));
}

}  // namespace

ActionBox python_action_box(const std::string& config_text) {
  const nlohmann::json d = parse_description(config_text);
  const nlohmann::json& action = space_of(d, "action");
  return action.contains("discrete") ? ActionBox{} : action_bounds(action);
}

EnvShape python_env_shape(const std::string& config_text) {
  const nlohmann::json d = parse_description(config_text);
  EnvShape shape;
  shape.name = "python";
  const nlohmann::json& action = space_of(d, "action");
  if (action.contains("discrete")) {
    shape.action_dim = 1;
    shape.num_actions = discrete_size(d, "action");
  } else {
    shape.action_dim = action_bounds(action).dim();
    shape.num_actions = 0;  // continuous
  }
  if (space_of(d, "observation").contains("discrete")) {
    shape.observation_dim = 1;
    shape.num_states = discrete_size(d, "observation");
  } else {
    shape.observation_dim = box_length(d.at("observation"), "observation", "D", kMaxBoxDim);
    shape.num_states = 0;
  }
  if (shape.num_actions > kMaxPythonActions)
    throw InputError("action_space Discrete(" + std::to_string(shape.num_actions) + "): at most " +
                     std::to_string(kMaxPythonActions) + " actions");
  const auto tasks = d.find("tasks");
  if (tasks == d.end() || !tasks->is_array() || tasks->empty())
    throw InputError("task_names must be a non-empty list of task names");
  for (const nlohmann::json& t : *tasks) {
    if (!t.is_string() || t.get<std::string>().empty()) throw InputError("task name " + t.dump() + " is not a non-empty string");
    if (shape.task_index(t.get<std::string>()) >= 0) throw InputError("task name " + t.dump() + " appears twice");
    shape.reward_names.push_back(t.get<std::string>());
  }
  return shape;
}

WisEstimator::WisEstimator(const Policy& policy, const EnvShape& shape, std::size_t window)
    : policy_(policy),
      obs_dim_(shape.observation_dim),
      action_dim_(shape.action_dim),
      tasks_(shape.reward_names.size()),
      window_(window) {
  if (window_ == 0) throw InputError("--eval-steps 0: the estimate needs a window of at least 1 step");
  obs_.resize(window_ * obs_dim_);
  actions_.resize(window_ * action_dim_);
  log_behavior_.resize(window_);
  rewards_.resize(window_ * tasks_);
}

void WisEstimator::observe(const double* obs, const double* action, double behavior_prob, const double* rewards) {
  std::copy_n(obs, obs_dim_, obs_.begin() + static_cast<std::ptrdiff_t>(next_ * obs_dim_));
  std::copy_n(action, action_dim_, actions_.begin() + static_cast<std::ptrdiff_t>(next_ * action_dim_));
  std::copy_n(rewards, tasks_, rewards_.begin() + static_cast<std::ptrdiff_t>(next_ * tasks_));
  log_behavior_[next_] = std::log(behavior_prob);
  next_ = (next_ + 1) % window_;
  count_ = std::min(count_ + 1, window_);
}

double WisEstimator::evaluate(std::size_t task, const double* theta) {
  // log ρ_i, then Σ ρ_i r_i / Σ ρ_i scaled by exp(−max log ρ) so that no weight overflows.
  std::vector<double> log_rho(count_);
  double top = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < count_; ++i) {
    log_rho[i] = policy_.log_prob(theta, &obs_[i * obs_dim_], &actions_[i * action_dim_]) - log_behavior_[i];
    top = std::max(top, log_rho[i]);
  }
  if (!std::isfinite(top)) return std::numeric_limits<double>::quiet_NaN();
  double weighted = 0.0, total = 0.0;
  for (std::size_t i = 0; i < count_; ++i) {
    const double w = std::exp(log_rho[i] - top);
    weighted += w * rewards_[i * tasks_ + task];
    total += w;
  }
  return weighted / total;
}

/// A Python environment's rewards are its own: it publishes no raw signals to express tasks over.
std::vector<TaskExpression> python_task_expressions(const std::string&) { return {}; }

std::unique_ptr<Evaluator> python_reward_evaluator(const std::string&, const Policy&, const EvalOptions&,
                                                   RewardExpression) {
  throw InputError("a Python environment publishes no raw signals: --reward is not supported for it");
}

/// The Python environment's row of env_families().
EnvFamily python_family() {
  EnvFamily family{"python", load_python_config, make_python_environment, make_python_policy,
                   make_python_evaluator, python_task_expressions, python_reward_evaluator, 0.01};
  family.shape = python_env_shape;
  return family;
}

}  // namespace chorus
