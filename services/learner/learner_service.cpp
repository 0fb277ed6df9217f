#include "learner_service.hpp"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "chorus/checkpoint.hpp"
#include "chorus/json_io.hpp"
#include "chorus/dds/bus.hpp"
#include "chorus/experiment.hpp"
#include "chorus/learner.hpp"
#include "chorus/random.hpp"
#include "service_support.hpp"

namespace chorus {
namespace {

using service::Clock;
using service::seconds_since;

std::string join(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ", ") + item;
  return out;
}

/// What a learner builds from an actor's EnvSpec.
struct ServedSpec {
  std::size_t task = 0;                  ///< reward channel learned
  std::unique_ptr<Policy> policy;        ///< the policy family (same as the actor's)
  std::unique_ptr<Evaluator> evaluator;  ///< on the learner's own environment copy
  dds::FlowMode flow = dds::FlowMode::kLossless;
  LearnerOptions options;  ///< in force (γ from the EnvSpec unless --gamma)
};

/// Builds the learner's side of `spec`; throws InputError when it cannot serve it (unknown
/// task, an environment this build lacks, shapes that disagree with the announced ones).
ServedSpec serve(const LearnerConfig& config, const dds::EnvSpecMsg& spec) {
  const EnvShape& shape = spec.shape;
  const int task_index = shape.task_index(config.task);
  if (task_index < 0)
    throw InputError("task '" + config.task +
                     "' is not one of its reward channels (expected one of: " + join(shape.reward_names) + ")");
  ServedSpec served;
  served.task = static_cast<std::size_t>(task_index);
  const std::unique_ptr<Environment> copy = make_environment(shape.name, spec.config_text, 0);
  const EnvShape& own = copy->shape();
  if (own.observation_dim != shape.observation_dim || own.action_dim != shape.action_dim ||
      own.num_actions != shape.num_actions || own.num_states != shape.num_states ||
      own.reward_names != shape.reward_names)
    throw InputError("the environment built from its configuration has other shapes than announced");
  served.policy = make_policy(shape.name, spec.config_text);
  EvalOptions eval;
  eval.rollout_steps = config.eval_steps;
  eval.seed = stream_seed(spec.seed, 0, Stream::kEvaluation);
  served.evaluator = make_evaluator(shape.name, spec.config_text, *served.policy, eval);
  served.flow = dds::parse_flow_mode(spec.flow);
  served.options = config.learner.resolve(shape.name);
  if (!config.gamma_given) served.options.gamma = spec.gamma;
  served.options.mode = parse_learner_mode(config.mode);
  served.options.validate();
  return served;
}

}  // namespace

void LearnerConfig::validate() const {
  if (task.empty()) throw InputError("--task must name a reward channel of the actor's EnvSpec");
  (void)dds::task_partition(task);  // the task's parameters go to its own DDS partition
  (void)parse_learner_mode(mode);
  (void)learner.resolve("maze");  // ranges of the learner options (the α default is resolved later)
  if (publish_every == 0) throw InputError("--publish-every 0 is out of range (expected >= 1)");
  if (!(checkpoint_every > 0.0 && std::isfinite(checkpoint_every)))
    throw InputError("--checkpoint-every " + std::to_string(checkpoint_every) + " is out of range (expected > 0 seconds)");
  if (eval_every == 0) throw InputError("--eval-every 0 is out of range (expected >= 1)");
  if (eval_steps == 0) throw InputError("--eval-steps 0 is out of range (expected >= 1)");
  if (domain < 0 || domain > dds::kMaxDomainId)
    throw InputError("--domain " + std::to_string(domain) + " is out of range (expected 0.." +
                     std::to_string(dds::kMaxDomainId) + ")");
  if (!(wait_timeout > 0.0 && wait_timeout <= 86400.0))
    throw InputError("--wait-timeout " + std::to_string(wait_timeout) + " is out of range (0, 86400] seconds");
  if (!(end_grace >= 0.0 && end_grace <= 3600.0))
    throw InputError("--end-grace " + std::to_string(end_grace) + " is out of range [0, 3600] seconds");
  if (!(status_period > 0.0 && status_period <= 3600.0))
    throw InputError("--status-period " + std::to_string(status_period) + " is out of range (0, 3600]");
  if (!std::filesystem::is_regular_file(profiles))
    throw InputError("--profiles '" + profiles + "' is not a readable file");
}

std::string LearnerConfig::to_json() const {
  nlohmann::json j;
  j["task"] = task;
  j["mode"] = mode;
  j["learner"] = learner.given_json();  // resolved against the actor's EnvSpec at start (γ from it unless given)
  j["publish_every"] = publish_every;
  j["domain"] = domain;
  j["profiles"] = profiles;
  j["eval_every"] = eval_every;
  j["eval_steps"] = eval_steps;
  j["out"] = out;
  j["wait_timeout"] = wait_timeout;
  j["end_grace"] = end_grace;
  j["actor_id"] = actor_id;
  j["status_period"] = status_period;
  j["checkpoint"] = checkpoint;
  j["checkpoint_every"] = checkpoint_every;
  return j.dump();
}

LearnerService::LearnerService(LearnerConfig config) : config_(std::move(config)) { config_.validate(); }

int LearnerService::Run() {
  const std::uint64_t learner_id = service::derive_process_id();
  spdlog::info("learner {:016x} config {}", learner_id, config_.to_json());
  // The checkpoint is read (and its directory checked) before anything else, so a corrupt or
  // misplaced one is a clear error at start.
  std::optional<LearnerCheckpoint> resumed;
  if (!config_.checkpoint.empty()) {
    try {
      if (std::filesystem::exists(config_.checkpoint)) resumed = load_checkpoint(config_.checkpoint);
      if (resumed && resumed->task != config_.task)
        throw InputError(config_.checkpoint + ": a checkpoint of task '" + resumed->task + "', not '" + config_.task + "'");
      const std::filesystem::path dir = std::filesystem::absolute(config_.checkpoint).parent_path();
      if (::access(dir.c_str(), W_OK) != 0)
        throw InputError(config_.checkpoint + ": the directory " + dir.string() + " is not writable");
    } catch (const InputError& e) {
      spdlog::error("{}", e.what());
      return kExitBadInput;
    }
  }

  dds::ParticipantConfig participant_config;
  participant_config.domain = config_.domain;
  participant_config.profiles_file = config_.profiles;
  participant_config.name = "chorus-learner-" + config_.task;
  dds::Participant participant(participant_config);
  dds::Notifier notifier;
  auto spec_reader = participant.env_spec_reader(&notifier);
  auto eos_reader = participant.end_of_stream_reader(&notifier);
  auto actor_status_reader = participant.actor_status_reader(nullptr);
  auto params_writer = participant.params_writer(config_.task);
  auto status_writer = participant.learner_status_writer(config_.task);

  // 1. The actor's EnvSpec (latched), within the deadline.
  std::optional<dds::EnvSpecMsg> spec;
  std::uint64_t spec_publisher = 0;
  const auto wait_start = Clock::now();
  while (!stop_.load() && !spec && seconds_since(wait_start) < config_.wait_timeout) {
    dds::EnvSpecMsg msg;
    dds::SampleMeta meta;
    while (!spec && spec_reader->take(msg, &meta))
      if (meta.valid_data && (config_.actor_id == 0 || msg.actor_id == config_.actor_id)) {
        spec = msg;
        spec_publisher = meta.publisher;
      }
    if (!spec) notifier.wait_for(std::chrono::milliseconds(50));
  }
  if (!spec) {
    if (stop_.load()) return 0;
    spdlog::error("no actor on domain {} within --wait-timeout {} s (is chorus-actor running with --domain {}?)",
                  config_.domain, config_.wait_timeout, config_.domain);
    return kExitNoActor;
  }
  const EnvShape& shape = spec->shape;
  spdlog::info("following actor {:016x} epoch {}: {} with tasks [{}], behavior {}, flow {}, seed {}", spec->actor_id,
               spec->epoch, shape.name, join(shape.reward_names), spec->behavior, spec->flow, spec->seed);

  // 2. Can this learner serve it?
  std::optional<ServedSpec> served;
  try {
    served = serve(config_, *spec);
  } catch (const InputError& e) {
    spdlog::error("cannot serve the EnvSpec of actor {:016x}: {}", spec->actor_id, e.what());
    return kExitBadInput;
  }
  const std::size_t task = served->task;
  const Policy& policy = *served->policy;
  Evaluator* evaluator = served->evaluator.get();
  const dds::FlowMode flow = served->flow;
  const LearnerOptions& options = served->options;
  Learner learner(policy, task, shape.reward_names.size(), options);
  std::uint32_t version = 0;
  // A checkpoint resumes θ, traces, stream position and parameter version; the Learner itself
  // resets the trace when the stream moved on meanwhile (new epoch or a sequence gap).
  if (resumed) {
    try {
      learner.restore(resumed->state);
    } catch (const InputError& e) {
      spdlog::error("{}: {}", config_.checkpoint, e.what());
      return kExitBadInput;
    }
    version = resumed->param_version;
    spdlog::info("resumed from {}: parameter version {}, {} steps trained, next step {}", config_.checkpoint, version,
                 learner.counters().steps_trained, learner.next_seq());
  }
  auto save = [&] {
    save_checkpoint(config_.checkpoint, {config_.task, options.describe(), version, learner.state()});
  };
  if (!config_.checkpoint.empty()) {
    try {
      save();  // now, so an unwritable path fails at start, not after an hour of learning
    } catch (const std::exception& e) {
      spdlog::error("cannot write the checkpoint: {}", e.what());
      return kExitBadInput;
    }
  }
  auto next_checkpoint = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(config_.checkpoint_every));
  const std::string method = options.mode == LearnerMode::kOnPolicy ? "onpolicy" : spec->behavior;
  spdlog::info("learning task {} (channel {}), {}, method {}", config_.task, task, options.describe(), method);

  std::unique_ptr<CurveWriter> curves;
  if (!config_.out.empty()) {
    std::filesystem::create_directories(config_.out);
    curves = std::make_unique<CurveWriter>(config_.out + "/curves.csv");
  }

  auto batch_reader = participant.transition_reader(flow, &notifier);

  // 3. Parameters out: now (so the actor's schedule includes this task), then periodically.
  auto publish = [&] {
    dds::PolicyParamsMsg msg;
    msg.task = config_.task;
    msg.version = ++version;
    msg.learner_id = learner_id;
    msg.steps_trained = learner.counters().steps_trained;
    msg.stream_seq = learner.next_seq();
    msg.publish_every = config_.publish_every;
    msg.theta = learner.theta();
    if (!params_writer->write(msg)) spdlog::warn("could not publish parameters version {}", version);
  };
  publish();

  // 4. The stream.
  double last_metric = std::numeric_limits<double>::quiet_NaN();
  std::optional<std::uint64_t> last_eval_step;
  std::uint64_t next_eval = 0;
  bool started = false;
  std::uint32_t stream_epoch = spec->epoch;
  std::uint64_t stream_actor = spec->actor_id;
  auto evaluate = [&](std::uint64_t step) {
    last_metric = evaluator->evaluate(task, learner.theta().data());
    last_eval_step = step;
    if (curves) {
      curves->write({method, 0, step, config_.task, evaluator->metric(), last_metric});
      curves->flush();
    }
  };
  TransitionBatch batch;
  std::uint64_t foreign_batches = 0;
  std::optional<std::uint64_t> end_total;
  auto end_seen_at = Clock::now();
  auto last_data_at = Clock::now();
  std::uint64_t actor_steps = 0;
  const auto run_start = Clock::now();
  auto status_window_start = run_start;
  std::uint64_t status_window_seq = 0;
  auto next_status = run_start;
  LearnerCounters logged = learner.counters();
  std::string finished_by = "stopped";

  // Evaluations and publications happen at multiples of --eval-every / --publish-every of the
  // actor's step count, splitting batches there (reading θ changes no later number, so the
  // learner stays bit-for-bit equal to the in-process runner at any cadence).
  auto next_multiple = [](std::uint64_t x, std::uint64_t m) { return (x / m + 1) * m; };
  std::uint64_t next_publish = 0;
  auto handle_batch = [&](const TransitionBatch& b) {
    const std::size_t n = b.size();
    if (!started || b.epoch != stream_epoch || b.actor_id != stream_actor) {
      if (!started) evaluate(b.first_seq);
      started = true;
      stream_epoch = b.epoch;
      stream_actor = b.actor_id;
      next_eval = next_multiple(b.first_seq, config_.eval_every);
      next_publish = next_multiple(b.first_seq, config_.publish_every);
    }
    // Boundaries lost in a gap: θ did not move during it, so it is θ at the first of them.
    if (next_eval <= b.first_seq) {
      evaluate(next_eval);
      next_eval = next_multiple(b.first_seq, config_.eval_every);
    }
    if (next_publish <= b.first_seq) {
      publish();
      next_publish = next_multiple(b.first_seq, config_.publish_every);
    }
    // Validated once; the steps are then learned in place, stopping at each boundary.
    const BatchProblem problem = learner.check(b, shape);
    if (problem != BatchProblem::kOk) spdlog::debug("refused batch at step {}: {}", b.first_seq, to_string(problem));
    std::size_t offset = 0;
    while (offset < n) {
      const std::uint64_t first = b.first_seq + offset;
      const std::uint64_t boundary = std::min(next_eval, next_publish);
      const std::size_t count = boundary < b.first_seq + n ? static_cast<std::size_t>(boundary - first) : n - offset;
      if (problem == BatchProblem::kOk) learner.consume_steps(b, offset, offset + count);
      offset += count;
      const std::uint64_t position = b.first_seq + offset;
      if (position == next_eval) {
        if (learner.next_seq() == position) evaluate(position);  // else refused: the gap rule catches up
        next_eval += config_.eval_every;
      }
      if (position == next_publish) {
        publish();
        next_publish += config_.publish_every;
      }
    }
  };

  auto publish_status = [&](bool finished) {
    WeightWindow window = learner.take_window();
    const LearnerCounters& c = learner.counters();
    const double elapsed = seconds_since(status_window_start);
    dds::LearnerStatusMsg status;
    status.task = config_.task;
    status.learner_id = learner_id;
    status.mode = to_string(options.mode);
    status.variant = options.describe();
    status.actor_id = spec->actor_id;
    status.epoch = stream_epoch;
    status.next_seq = learner.next_seq();
    status.lag_steps = actor_steps > learner.next_seq() ? actor_steps - learner.next_seq() : 0;
    status.steps_per_second = elapsed > 0 ? static_cast<double>(c.transitions_seen - status_window_seq) / elapsed : 0;
    status.transitions_seen = c.transitions_seen;
    status.steps_trained = c.steps_trained;
    status.trace_resets = c.trace_resets;
    status.gaps = c.gaps;
    status.steps_missed = c.steps_missed;
    status.bad_batches = c.bad_batches;
    status.mean_rho = window.mean_rho();
    status.max_rho = window.max_rho;
    status.effective_sample_size = window.effective_sample_size();
    status.avg_reward = window.mean_reward();
    status.params_version = version;
    status.metric = evaluator->metric();
    status.metric_value = last_metric;
    status.finished = finished;
    status_writer->write(status);
    status_window_start = Clock::now();
    status_window_seq = c.transitions_seen;
    return status;
  };

  // A replacement actor with the same environment, tasks and flow mode is followed once the
  // current one is gone (its EnvSpec writer lost) or silent (no batch and no status for 3 s):
  // the Learner then sees a new stream and resets its trace. Candidates wait until then.
  bool actor_gone = false;
  auto last_heard_at = Clock::now();  // last batch or ActorStatus of the followed actor
  std::optional<dds::EnvSpecMsg> candidate;
  std::uint64_t candidate_publisher = 0;
  auto follow_replacements = [&] {
    for (std::uint64_t lost : spec_reader->take_lost_publishers()) {
      if (lost == spec_publisher && !actor_gone) {
        actor_gone = true;
        spdlog::warn("actor {:016x} is gone without ending its stream; waiting for a replacement", spec->actor_id);
      }
      if (candidate && lost == candidate_publisher) candidate.reset();
    }
    dds::EnvSpecMsg newer;
    dds::SampleMeta meta;
    while (spec_reader->take(newer, &meta)) {
      if (!meta.valid_data || (config_.actor_id != 0 && newer.actor_id != config_.actor_id)) continue;
      if (newer.actor_id == spec->actor_id) {
        if (newer.epoch != spec->epoch)
          spdlog::warn("actor {:016x} restarted (epoch {} -> {}); continuing on the new stream", newer.actor_id,
                       spec->epoch, newer.epoch);
        spec->epoch = newer.epoch;
        spec_publisher = meta.publisher;
        actor_gone = false;
        continue;
      }
      const bool compatible = newer.shape.name == shape.name && newer.config_text == spec->config_text &&
                              newer.shape.reward_names == shape.reward_names && newer.flow == spec->flow;
      if (!compatible) {
        spdlog::warn("ignoring actor {:016x}: its environment, tasks or flow differ from actor {:016x}'s",
                     newer.actor_id, spec->actor_id);
        continue;
      }
      spdlog::info("actor {:016x} is a possible replacement of {:016x}", newer.actor_id, spec->actor_id);
      candidate = newer;
      candidate_publisher = meta.publisher;
    }
    if (candidate && (actor_gone || seconds_since(last_heard_at) > 3.0)) {
      spdlog::info("following actor {:016x} epoch {} (replaces {:016x})", candidate->actor_id, candidate->epoch,
                   spec->actor_id);
      *spec = *candidate;
      spec_publisher = candidate_publisher;
      candidate.reset();
      actor_gone = false;
      end_total.reset();
      last_heard_at = Clock::now();
    }
  };

  for (;;) {
    if (stop_.load()) break;
    notifier.wait_for(std::chrono::milliseconds(50));
    follow_replacements();
    dds::SampleMeta meta;
    while (!stop_.load() && batch_reader->take(batch, &meta)) {
      if (!meta.valid_data) continue;
      if (batch.actor_id != spec->actor_id) {
        ++foreign_batches;
        continue;
      }
      last_data_at = Clock::now();
      last_heard_at = last_data_at;
      handle_batch(batch);
    }
    dds::EndOfStreamMsg eos;
    while (eos_reader->take(eos, &meta))
      if (meta.valid_data && eos.actor_id == spec->actor_id && eos.epoch == spec->epoch && !end_total) {
        end_total = eos.total_steps;
        end_seen_at = Clock::now();
        spdlog::info("actor announced the end of its stream at {} steps", eos.total_steps);
      }
    dds::ActorStatusMsg actor_status;
    while (actor_status_reader->take(actor_status, &meta))
      if (meta.valid_data && actor_status.actor_id == spec->actor_id) {
        actor_steps = actor_status.steps;
        last_heard_at = Clock::now();
      }

    if (!config_.checkpoint.empty() && Clock::now() >= next_checkpoint) {
      try {
        save();
      } catch (const std::exception& e) {
        spdlog::warn("checkpoint failed (learning goes on): {}", e.what());
      }
      next_checkpoint = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(config_.checkpoint_every));
    }
    if (Clock::now() >= next_status) {
      const dds::LearnerStatusMsg status = publish_status(false);
      const LearnerCounters& c = learner.counters();
      spdlog::info("step {} {:.0f} steps/s {} {:.4g} rho mean {:.3g} max {:.3g} ess {:.0f} resets {} gaps {} v{}",
                   status.next_seq, status.steps_per_second, status.metric, last_metric, status.mean_rho,
                   status.max_rho, status.effective_sample_size, c.trace_resets, c.gaps, version);
      if (c.gaps > logged.gaps)
        spdlog::warn("{} sequence gaps ({} steps missed) since the last report; trace reset", c.gaps - logged.gaps,
                     c.steps_missed - logged.steps_missed);
      if (c.bad_batches > logged.bad_batches)
        spdlog::warn("{} malformed batches refused since the last report", c.bad_batches - logged.bad_batches);
      logged = c;
      next_status += std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(config_.status_period));
      if (next_status < Clock::now()) next_status = Clock::now();
    }
    if (end_total) {
      const bool complete = learner.next_seq() >= *end_total;
      const auto quiet_since = std::max(end_seen_at, last_data_at);
      const bool quiet = std::chrono::duration<double>(Clock::now() - quiet_since).count() >= config_.end_grace;
      if (complete || (quiet && flow == dds::FlowMode::kRealtime) || *end_total == 0) {
        finished_by = complete ? "end_of_stream" : "end_of_stream_incomplete";
        break;
      }
      if (quiet && flow == dds::FlowMode::kLossless && seconds_since(quiet_since) > 30.0) {
        spdlog::warn("lossless stream ended at {} but only {} steps arrived", *end_total, learner.next_seq());
        finished_by = "end_of_stream_incomplete";
        break;
      }
    }
  }

  // 5. Outputs and final parameters.
  if (started && (!last_eval_step || *last_eval_step != learner.next_seq())) evaluate(learner.next_seq());
  publish();
  publish_status(true);
  if (!config_.checkpoint.empty()) {
    try {
      save();
    } catch (const std::exception& e) {
      spdlog::error("final checkpoint failed: {}", e.what());
    }
  }
  if (!params_writer->wait_for_acknowledgments(std::chrono::seconds(2)))
    spdlog::debug("final parameters not acknowledged by every reader");
  const LearnerCounters& c = learner.counters();
  const double seconds = seconds_since(run_start);
  spdlog::info("{}: {} steps seen, {} trained, {} resets, {} gaps ({} steps missed), {} bad batches, {} {:.6g}",
               finished_by, c.transitions_seen, c.steps_trained, c.trace_resets, c.gaps, c.steps_missed, c.bad_batches,
               evaluator->metric(), last_metric);
  if (!config_.out.empty()) {
    nlohmann::json j;
    j["task"] = config_.task;
    j["task_index"] = task;
    j["learner_id"] = learner_id;
    j["actor_id"] = stream_actor;
    j["epoch"] = stream_epoch;
    j["env"] = shape.name;
    j["method"] = method;
    j["behavior"] = spec->behavior;
    j["flow"] = spec->flow;
    j["seed"] = spec->seed;
    j["variant"] = options.describe();
    j["preset"] = options.preset;
    j["learner_settings"] = settings_json(options);
    j["gamma"] = options.gamma;
    j["alpha"] = options.alpha;
    j["finished_by"] = finished_by;
    j["steps"] = learner.next_seq();
    j["end_of_stream_steps"] = end_total ? nlohmann::json(*end_total) : nlohmann::json(nullptr);
    j["seconds"] = seconds;
    j["version"] = version;
    j["metric"] = evaluator->metric();
    j["final_metric"] = std::isfinite(last_metric) ? nlohmann::json(last_metric) : nlohmann::json(nullptr);
    j["counters"] = c;  // chorus/json_io.hpp
    j["foreign_batches"] = foreign_batches;
    j["theta"] = learner.theta();
    const std::string path = config_.out + "/final_params.json";
    std::ofstream(path) << j.dump(2) << '\n';
    spdlog::info("wrote {} and {}/curves.csv", path, config_.out);
  }
  return 0;
}

}  // namespace chorus
