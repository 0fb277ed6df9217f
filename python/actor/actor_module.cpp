// chorus._actor: a Python environment as the environment of a real chorus actor. The actor
// service runs in this process (its loop on a worker thread) and steps the Python object
// through PythonEnvironment, a C++ Environment that calls it under the GIL; the stream over
// DDS is the one chorus-actor publishes. chorus.serve_actor (python/chorus) is the friendly API.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <future>
#include <sstream>

#include "actor_service.hpp"
#include "chorus/app/support.hpp"
#include "chorus/python_env.hpp"
#include "chorus/random.hpp"

namespace py = pybind11;

namespace chorus {
namespace {

/// A Python object with Gymnasium-style reset/step as a chorus Environment. Every call holds
/// the GIL; a Python exception or a result of the wrong type or shape becomes an
/// EnvironmentFailure naming the call and the problem. An episode's end (terminated or
/// truncated) resets the object: chorus tasks are continuing.
class PythonEnvironment final : public Environment {
 public:
  /// Describes `env` with `config_text` (python_env_shape) and resets it with `seed`.
  PythonEnvironment(py::object env, std::string config_text, std::uint64_t seed)
      : env_(std::move(env)),
        config_text_(std::move(config_text)),
        shape_(python_env_shape(config_text_)),
        box_(python_action_box(config_text_)),
        observation_(shape_.observation_dim, 0.0) {
    py::gil_scoped_acquire gil;
    reset("reset(seed=" + std::to_string(seed) + ")", py::int_(seed));
  }
  ~PythonEnvironment() override {
    py::gil_scoped_acquire gil;
    env_ = py::object();
  }
  PythonEnvironment(const PythonEnvironment&) = delete;
  PythonEnvironment& operator=(const PythonEnvironment&) = delete;

  const EnvShape& shape() const override { return shape_; }
  const std::string& config_text() const override { return config_text_; }
  const double* observation() const override { return observation_.data(); }
  /// No raw signals: a Python environment's rewards are its own (no --reward tasks over it).
  const double* signals() const override { return nullptr; }
  /// Steps with the action index (Discrete actions) or with the action clipped into the Box
  /// as a float64 array of shape (M,) (the policy's sample is unclipped: docs/python.md).
  void step(const double* action, double* rewards) override {
    py::gil_scoped_acquire gil;
    py::object argument;
    std::string call;
    if (shape_.discrete_actions()) {
      const auto index = static_cast<long>(action[0]);
      argument = py::int_(index);
      call = "step(" + std::to_string(index) + ")";
    } else {
      py::array_t<double> clipped(static_cast<py::ssize_t>(box_.dim()));
      box_.clip(action, clipped.mutable_data());
      call = "step([";
      char text[32];
      for (std::size_t i = 0; i < box_.dim(); ++i) {
        std::snprintf(text, sizeof text, "%s%.6g", i == 0 ? "" : ", ", clipped.data()[i]);
        call += text;
      }
      call += "])";
      argument = std::move(clipped);
    }
    const py::object result = guarded(call, [&] { return env_.attr("step")(argument); });
    if (!py::isinstance<py::tuple>(result) || py::len(result) != 5)
      fail(call, "returned " + shown(result) + ": expected (obs, rewards, terminated, truncated, info)");
    const py::tuple parts = result.cast<py::tuple>();
    set_observation(call, parts[0]);
    set_rewards(call, parts[1], rewards);
    if (truthy(call, parts[2]) || truthy(call, parts[3])) reset("reset() after an episode's end", py::none());
  }

 private:
  [[noreturn]] static void fail(const std::string& call, const std::string& problem) {
    throw EnvironmentFailure("the Python environment's " + call + " " + problem);
  }
  static std::string shown(const py::handle& value) {
    std::string text = py::repr(value).cast<std::string>();
    return text.size() > 200 ? text.substr(0, 200) + "..." : text;
  }
  template <class F>
  static py::object guarded(const std::string& call, F&& f) {
    try {
      return f();
    } catch (py::error_already_set& e) {
      fail(call, std::string("raised ") + e.what());
    }
  }
  static bool truthy(const std::string& call, const py::handle& value) {
    try {
      return py::bool_(py::reinterpret_borrow<py::object>(value)).cast<bool>();
    } catch (py::error_already_set& e) {
      fail(call, "returned a terminated/truncated flag that is not a truth value: " + std::string(e.what()));
    }
  }
  void reset(const std::string& call, const py::object& seed) {
    const py::object result = guarded(call, [&] {
      return seed.is_none() ? env_.attr("reset")() : env_.attr("reset")(py::arg("seed") = seed);
    });
    if (!py::isinstance<py::tuple>(result) || py::len(result) != 2)
      fail(call, "returned " + shown(result) + ": expected (obs, info)");
    set_observation(call, result.cast<py::tuple>()[0]);
  }
  void set_observation(const std::string& call, const py::handle& obs) {
    if (shape_.num_states == 0) return set_box_observation(call, obs);
    const std::string expected = ": expected an integer state in [0, " + std::to_string(shape_.num_states) +
                                 ") (observation_space Discrete(" + std::to_string(shape_.num_states) + "))";
    if (py::isinstance<py::bool_>(obs) || PyIndex_Check(obs.ptr()) == 0) fail(call, "returned observation " + shown(obs) + expected);
    const long state = py::reinterpret_borrow<py::object>(obs).cast<long>();
    if (state < 0 || static_cast<std::size_t>(state) >= shape_.num_states)
      fail(call, "returned observation " + std::to_string(state) + expected);
    observation_[0] = static_cast<double>(state);
  }
  void set_box_observation(const std::string& call, const py::handle& obs) {
    const std::size_t dim = shape_.observation_dim;
    const std::string expected = ": expected " + std::to_string(dim) + " finite numbers (observation_space Box of shape (" +
                                 std::to_string(dim) + ",))";
    if (!finite_numbers(obs, dim, observation_.data())) fail(call, "returned observation " + shown(obs) + expected);
  }
  /// Copies `value` into `out` when it is `n` finite numbers (a flat sequence or array; a
  /// scalar for n = 1); false otherwise.
  static bool finite_numbers(const py::handle& value, std::size_t n, double* out) {
    py::array_t<double> array;
    try {
      array = py::array_t<double, py::array::forcecast>::ensure(value);
    } catch (py::error_already_set&) {}
    if (!array || array.ndim() > 1 || static_cast<std::size_t>(array.size()) != n) return false;
    for (std::size_t k = 0; k < n; ++k) {
      out[k] = array.data()[k];
      if (!std::isfinite(out[k])) return false;
    }
    return true;
  }
  void set_rewards(const std::string& call, const py::handle& value, double* rewards) const {
    const std::size_t tasks = shape_.reward_names.size();
    const std::string expected = ": expected " + std::to_string(tasks) + " finite numbers, one per task of task_names";
    if (!finite_numbers(value, tasks, rewards)) fail(call, "returned rewards " + shown(value) + expected);
  }

  py::object env_;
  std::string config_text_;
  EnvShape shape_;
  ActionBox box_;                    ///< Box actions: the bounds the env's actions are clipped into (empty: Discrete)
  std::vector<double> observation_;  ///< observation_dim values: the state index, or the Box vector
};

/// ActorConfig from flag arguments ("--domain", "232", ...), parsed by the actor's own flags.
ActorConfig parse_actor_flags(const std::vector<std::string>& args) {
  ActorConfig config;
  config.dds.profiles = dds::default_profiles_file();
  CLI::App app{"chorus.serve_actor", "serve_actor"};
  add_config_flags(app, config);
  std::vector<std::string> reversed(args.rbegin(), args.rend());  // CLI11 takes them last first
  try {
    app.parse(reversed);
  } catch (const CLI::ParseError& e) {
    throw InputError(e.what());
  }
  config.env.env = "python";
  config.apply_preset(app);
  config.validate();  // before the environment is reset
  return config;
}

/// Runs the actor on a worker thread; Ctrl-C (KeyboardInterrupt) stops it cleanly.
py::dict serve(py::object env, const std::string& description, const std::vector<std::string>& args,
               const std::string& log_level) {
  ActorConfig config = parse_actor_flags(args);
  app::configure_logging(log_level, "actor");
  py::dict out;
  std::unique_ptr<PythonEnvironment> environment;
  try {
    environment = std::make_unique<PythonEnvironment>(std::move(env), description,
                                                      stream_seed(config.seed, 0, Stream::kEnvironment));
  } catch (const EnvironmentFailure& e) {  // the first reset: nothing was published yet
    out["exit_code"] = 1;
    out["failure"] = e.what();
    return out;
  }
  ActorService service(config, std::move(environment));
  if (!config.out.empty()) app::prepare_output_dir("--out", config.out);
  std::future<int> running = std::async(std::launch::async, [&service] { return service.Run(); });
  bool interrupted = false;
  for (;;) {
    {
      py::gil_scoped_release release;
      if (running.wait_for(std::chrono::milliseconds(100)) == std::future_status::ready) break;
    }
    if (!interrupted && PyErr_CheckSignals() != 0) {
      interrupted = true;  // the KeyboardInterrupt stays set; raised once the stream has ended
      service.Stop();
    }
  }
  int code = 0;
  {
    py::gil_scoped_release release;
    code = running.get();
  }
  if (interrupted) throw py::error_already_set();
  out["exit_code"] = code;
  out["failure"] = service.failure().empty() ? py::object(py::none()) : py::object(py::str(service.failure()));
  return out;
}

}  // namespace
}  // namespace chorus

PYBIND11_MODULE(_actor, m) {
  using namespace chorus;
  m.doc() = "chorus actor service (C++, DDS) stepping a Python environment";
  py::module_::import("chorus._core");  // its InputError translator (ValueError) serves this module too
  m.def("serve", &serve, py::arg("env"), py::arg("description"), py::arg("args"), py::arg("log_level"),
        "Runs a chorus actor on `env` described by `description` (JSON), configured by chorus-actor flag "
        "arguments; returns {exit_code, failure}.");
  m.def("flags", [] {
    std::vector<std::pair<std::string, std::string>> out;
    ActorConfig config;
    ActorConfig::each_field(config, [&out](const Field& field, auto&) { out.emplace_back(field.flag, field.help); });
    return out;
  }, "(flag, help) of every chorus-actor configuration field, in order.");
  m.def("describe", [](const std::string& description) { (void)python_env_shape(description); },
        py::arg("description"),
        "Checks a Python environment's description (JSON); raises ValueError naming what is unsupported.");
}
