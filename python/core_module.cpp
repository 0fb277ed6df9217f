// chorus._core: the C++ core for Python (pybind11). The friendly API (chorus.make,
// chorus.experiment, spaces, progress) is the pure-Python package beside it.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>

#include "chorus/experiment.hpp"
#include "chorus/learner.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/registry.hpp"

namespace py = pybind11;

namespace chorus {
namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;

/// An environment with the policy family its tasks use, rebuilt on reset(seed).
class PyEnvironment {
 public:
  PyEnvironment(const std::string& env, const std::string& config_text, std::uint64_t seed)
      : env_(env), config_text_(config_text), environment_(make_environment(env, config_text, seed)),
        rewards_(environment_->shape().reward_names.size()) {}
  void reset(std::uint64_t seed) { environment_ = make_environment(env_, config_text_, seed); }
  Array observation() const {
    const EnvShape& s = environment_->shape();
    Array out(static_cast<py::ssize_t>(s.observation_dim));
    std::copy_n(environment_->observation(), s.observation_dim, out.mutable_data());
    return out;
  }
  Array step(const Array& action) {
    const EnvShape& s = environment_->shape();
    if (static_cast<std::size_t>(action.size()) != s.action_dim)
      throw InputError("action has " + std::to_string(action.size()) + " values (expected " +
                       std::to_string(s.action_dim) + ")");
    environment_->step(action.data(), rewards_.data());
    Array out(static_cast<py::ssize_t>(rewards_.size()));
    std::copy(rewards_.begin(), rewards_.end(), out.mutable_data());
    return out;
  }
  const EnvShape& shape() const { return environment_->shape(); }
  const std::string& config_text() const { return config_text_; }

 private:
  std::string env_, config_text_;
  std::unique_ptr<Environment> environment_;
  std::vector<double> rewards_;
};

/// A Learner with the policy it needs, fed NumPy batches.
class PyLearner {
 public:
  PyLearner(const std::string& env, const std::string& config_text, std::size_t task, std::size_t num_tasks,
            const LearnerOptions& options)
      : policy_(make_policy(env, config_text)), learner_(*policy_, task, num_tasks, options) {}
  void consume(const Array& observations, const Array& actions, const Array& behavior_prob, const Array& rewards,
               const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& behavior_policy) {
    const auto steps = static_cast<std::size_t>(behavior_prob.size());
    if (steps == 0) return;
    const std::size_t obs_dim = static_cast<std::size_t>(observations.size()) / steps;
    const std::size_t act_dim = static_cast<std::size_t>(actions.size()) / steps;
    const std::size_t rew_dim = static_cast<std::size_t>(rewards.size()) / steps;
    if (obs_dim * steps != static_cast<std::size_t>(observations.size()) ||
        act_dim * steps != static_cast<std::size_t>(actions.size()) ||
        rew_dim * steps != static_cast<std::size_t>(rewards.size()) ||
        static_cast<std::size_t>(behavior_policy.size()) != steps)
      throw InputError("batch arrays disagree on the number of steps (" + std::to_string(steps) + " behavior probabilities)");
    for (std::size_t i = 0; i < steps; ++i) {
      if (!(behavior_prob.data()[i] > 0.0)) throw InputError("behavior_prob[" + std::to_string(i) + "] must be > 0");
      learner_.step(observations.data() + i * obs_dim, actions.data() + i * act_dim, behavior_prob.data()[i],
                    rewards.data() + i * rew_dim, behavior_policy.data()[i]);
    }
  }
  Array theta() const {
    const std::vector<double>& t = learner_.theta();
    Array out(static_cast<py::ssize_t>(t.size()));
    std::copy(t.begin(), t.end(), out.mutable_data());
    return out;
  }
  void set_theta(const Array& theta) {
    learner_.set_theta(std::vector<double>(theta.data(), theta.data() + theta.size()));
  }
  double probability(const Array& obs, const Array& action) const {
    return std::exp(policy_->log_prob(learner_.theta().data(), obs.data(), action.data()));
  }
  py::dict counters() const {
    const LearnerCounters& c = learner_.counters();
    py::dict d;
    d["transitions_seen"] = c.transitions_seen;
    d["steps_trained"] = c.steps_trained;
    d["steps_skipped_other"] = c.steps_skipped_other;
    d["trace_resets"] = c.trace_resets;
    d["nonfinite_updates"] = c.nonfinite_updates;
    return d;
  }
  std::string variant() const { return learner_.options().describe(); }

 private:
  std::unique_ptr<Policy> policy_;
  Learner learner_;
};

LearnerOptions resolve(const std::string& env, const std::string& preset, const std::map<std::string, std::string>& settings) {
  std::vector<std::pair<std::string, std::string>> given(settings.begin(), settings.end());
  return resolve_learner_options(env, preset, given);
}

/// Runs chorus-experiment's in-process runner with `options` (ExperimentConfig's field keys
/// and their values as text); returns (rows, summary.json text).
py::tuple experiment(const std::vector<std::pair<std::string, std::string>>& options, const std::string& preset,
                     const std::map<std::string, std::string>& settings,
                     const std::map<std::string, std::map<std::string, std::string>>& task_settings,
                     const std::function<void(std::uint64_t, std::uint64_t)>& progress) {
  ExperimentConfig config;
  assign_fields(config, options);
  std::vector<TaskSetting> own;  // the names are checked on the Python side (TypeError)
  for (const auto& [task, values] : task_settings)
    for (const auto& [name, value] : values) own.push_back({task, name, value});
  std::vector<std::string> keys;  // the options given override the preset's behavior spread
  for (const auto& option : options) keys.push_back(option.first);
  config.resolve_preset(preset, {settings.begin(), settings.end()}, own, keys);
  config.validate();
  std::vector<CurveRow> rows;
  {
    py::gil_scoped_release release;
    std::mutex mutex;
    rows = run_experiment(config, [&](std::uint64_t done, std::uint64_t total) {
      const std::lock_guard<std::mutex> lock(mutex);
      py::gil_scoped_acquire acquire;
      progress(done, total);
    });
  }
  py::list out;
  for (const CurveRow& r : rows) out.append(py::make_tuple(r.method, r.trial, r.step, r.task, r.metric, r.value));
  return py::make_tuple(out, config_json(config));
}

/// EnvOptions, EnvShape, Environment and the functions that load and describe environments.
void bind_environments(py::module_& m) {
  py::class_<EnvOptions>(m, "EnvOptions", "Where an environment's configuration comes from.")
      .def(py::init<>())
      .def_readwrite("env", &EnvOptions::env)
      .def_readwrite("maze_file", &EnvOptions::maze_file)
      .def_readwrite("features", &EnvOptions::features)
      .def_readwrite("crawler_file", &EnvOptions::crawler_file);
  m.def("load_env_config", &load_env_config, "Configuration text of an environment (the maze file's text).");
  m.def("supported_envs", &supported_envs, "Names of the environments this build supports.");

  py::class_<EnvShape>(m, "EnvShape", "Observation/action shapes and task names.")
      .def_readonly("name", &EnvShape::name)
      .def_readonly("observation_dim", &EnvShape::observation_dim)
      .def_readonly("num_states", &EnvShape::num_states)
      .def_readonly("action_dim", &EnvShape::action_dim)
      .def_readonly("num_actions", &EnvShape::num_actions)
      .def_readonly("reward_names", &EnvShape::reward_names);
  m.def("env_shape", &env_shape, py::arg("env"), py::arg("config_text"),
        "The shapes of environment `env` from its configuration text (raises ValueError).");

  py::class_<PyEnvironment>(m, "Environment", "A continuing environment with one reward per task.")
      .def(py::init<const std::string&, const std::string&, std::uint64_t>(), py::arg("env"),
           py::arg("config_text"), py::arg("seed"))
      .def("reset", &PyEnvironment::reset, py::arg("seed"), "Rebuilds the environment from `seed`.")
      .def("observation", &PyEnvironment::observation, "The current observation.")
      .def("step", &PyEnvironment::step, py::arg("action"), "Performs `action`; returns one reward per task.")
      .def_property_readonly("shape", &PyEnvironment::shape, py::return_value_policy::reference_internal)
      .def_property_readonly("config_text", &PyEnvironment::config_text);
}

/// LearnerOptions and the presets and settings that resolve them.
void bind_learner_options(py::module_& m) {
  py::class_<LearnerOptions>(m, "LearnerOptions", "Resolved options of one task learner.")
      .def("describe", &LearnerOptions::describe)
      .def_readonly("preset", &LearnerOptions::preset)
      .def_readonly("alpha", &LearnerOptions::alpha);
  m.def("preset_scope", py::overload_cast<const std::string&, const std::string&>(&preset_scope), py::arg("env"),
        py::arg("config_text"), "What a preset's values are chosen by: the environment, or ENV/VARIANT (crawler/grid).");
  m.def("resolve_learner_options", &resolve, py::arg("env"), py::arg("preset"), py::arg("settings"),
        "Preset `preset` for `env` with `settings` (flag name -> text) on top; raises ValueError.");
  m.def("settings_json", [](const LearnerOptions& o) { return settings_json(o).dump(); },
        "The resolved settings as JSON text.");
  m.def("presets", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const Preset& p : presets()) out.emplace_back(p.name, p.summary);
    return out;
  }, "(name, summary) of every learner preset.");
  m.def("settings", [] {
    std::vector<std::pair<std::string, std::string>> out;
    for (const LearnerSetting& s : learner_settings()) out.emplace_back(s.name, s.help);
    return out;
  }, "(name, help) of every learner setting.");
}

/// The task learner, Learner.
void bind_learner(py::module_& m) {
  py::class_<PyLearner>(m, "Learner", "One task learner (the paper's Figure 1 or the critic estimator).")
      .def(py::init<const std::string&, const std::string&, std::size_t, std::size_t, const LearnerOptions&>(),
           py::arg("env"), py::arg("config_text"), py::arg("task"), py::arg("num_tasks"), py::arg("options"))
      .def("consume", &PyLearner::consume, py::arg("observations"), py::arg("actions"), py::arg("behavior_prob"),
           py::arg("rewards"), py::arg("behavior_policy"), "Learns from a batch of consecutive steps, in order.")
      .def_property("theta", &PyLearner::theta, &PyLearner::set_theta, "The parameters θ (a copy).")
      .def("probability", &PyLearner::probability, py::arg("observation"), py::arg("action"),
           "π(action | observation) under the current θ.")
      .def_property_readonly("counters", &PyLearner::counters)
      .def_property_readonly("variant", &PyLearner::variant);
}

/// The in-process experiment runner and its options.
void bind_experiment(py::module_& m) {
  m.def("experiment", &experiment, py::arg("options"), py::arg("preset"), py::arg("settings"),
        py::arg("task_settings"), py::arg("progress"),
        "chorus-experiment's runner: returns (curve rows, config JSON) and writes the options' out.");
  m.def("experiment_fields", [] {
    std::vector<std::tuple<std::string, std::string, std::string>> out;
    ExperimentConfig defaults;
    const nlohmann::json values = fields_json(defaults);
    ExperimentConfig::each_field(defaults, [&](const Field& field, const auto&) {
      out.emplace_back(field.key(), field.help, values[field.key()].dump());
    });
    return out;
  }, "(key, help, default as JSON) of every chorus-experiment option, in the command's order.");
}

}  // namespace
}  // namespace chorus

PYBIND11_MODULE(_core, m) {
  m.doc() = "chorus core (C++): environments, the task learner, the in-process experiment runner";
  py::register_exception<chorus::InputError>(m, "InputError", PyExc_ValueError);
  chorus::bind_environments(m);
  chorus::bind_learner_options(m);
  chorus::bind_learner(m);
  chorus::bind_experiment(m);
}
