// The Python environment's row of the environment table: an environment that lives in its
// chorus.serve_actor process. Learners know it from its description only: its shapes, the
// tabular policy, and an estimate of the metric from the stream.
#include <algorithm>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "chorus/python_env.hpp"
#include "chorus/tabular.hpp"

namespace chorus {
namespace {

constexpr std::size_t kMaxPythonActions = 64;  // the tabular policy's bound

std::size_t discrete_size(const nlohmann::json& description, const char* space) {
  const auto it = description.find(space);
  const std::string shown = it == description.end() ? std::string("missing") : it->dump();
  if (it == description.end() || !it->is_object() || !it->contains("discrete"))
    throw InputError(std::string(space) + "_space " + shown +
                     ": chorus learners support a Discrete observation (a state index) with Discrete actions "
                     "(tabular softmax policy); other spaces are not supported");
  const nlohmann::json& n = it->at("discrete");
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
  return std::make_unique<TabularSoftmaxPolicy>(shape.num_states, shape.num_actions);
}

std::unique_ptr<Evaluator> make_python_evaluator(const std::string& config_text, const Policy& policy,
                                                 const EvalOptions& options) {
  return std::make_unique<WisEstimator>(policy, python_env_shape(config_text),
                                        static_cast<std::size_t>(options.rollout_steps));
}

}  // namespace

EnvShape python_env_shape(const std::string& config_text) {
  nlohmann::json d;
  try {
    d = nlohmann::json::parse(config_text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(std::string("Python environment description is not JSON: ") + e.what());
  }
  if (!d.is_object()) throw InputError("Python environment description " + d.dump() + " is not a JSON object");
  EnvShape shape;
  shape.name = "python";
  shape.observation_dim = 1;
  shape.num_states = discrete_size(d, "observation");
  shape.action_dim = 1;
  shape.num_actions = discrete_size(d, "action");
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
