#include "chorus/learner_settings.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>

#include "chorus/actor.hpp"
#include "chorus/config_fields.hpp"
#include "chorus/demand.hpp"
#include "chorus/environment.hpp"
#include "chorus/registry.hpp"

namespace chorus {
namespace {

double parse_number(const char* name, const std::string& text) {
  errno = 0;
  char* end = nullptr;
  const double value = std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || errno == ERANGE)
    throw InputError(std::string("--") + name + " '" + text + "' is not a number");
  return value;
}

/// True when a preset value for `value_env` ("": every environment, "crawler", or a variant
/// "crawler/grid") applies in preset scope `scope` (preset_scope: "maze", "crawler/grid").
bool applies_in(const char* value_env, const std::string& scope) {
  const std::string env(value_env);
  return env.empty() || env == scope || scope.rfind(env + "/", 0) == 0;
}

/// A setting that is one double field of LearnerOptions.
#define CHORUS_NUMBER_SETTING(NAME, FIELD, APPLIES, HELP)                                                   \
  LearnerSetting {                                                                                         \
    NAME, HELP, APPLIES, [](LearnerOptions& o, const std::string& v) { o.FIELD = parse_number(NAME, v); }, \
        [](const LearnerOptions& o) { return nlohmann::json(o.FIELD); }                                   \
  }

}  // namespace

const std::vector<LearnerSetting>& learner_settings() {
  static const std::vector<LearnerSetting> settings = {
      {"estimator",
       "reinforce (the paper's Figure 1) | critic (off-policy differential actor-critic) | expected (expected "
       "policy gradient of an action-value critic)",
       AppliesTo::kEvery, [](LearnerOptions& o, const std::string& v) { o.estimator = parse_estimator(v); },
       [](const LearnerOptions& o) { return nlohmann::json(to_string(o.estimator)); }},
      CHORUS_NUMBER_SETTING("alpha", alpha, AppliesTo::kEvery,
                            "policy step size >= 0 (default: 0.01 maze, 0.02 crawler, as in the paper)"),
      CHORUS_NUMBER_SETTING("truncate", truncate, AppliesTo::kEvery,
                            "truncate importance weights at c, rho = min(rho, c) (0 = off; default 0)"),
      CHORUS_NUMBER_SETTING("gamma", gamma, AppliesTo::kReinforce, "reinforce: discount factor, 0 <= gamma < 1 (0.9)"),
      {"step", "reinforce: normalized (paper: alpha * dbar / |dbar|_1) | plain (alpha * dbar)",
       AppliesTo::kReinforce, [](LearnerOptions& o, const std::string& v) { o.step = parse_step_rule(v); },
       [](const LearnerOptions& o) { return nlohmann::json(to_string(o.step)); }},
      {"baseline", "reinforce: reinforcement baseline constant | average", AppliesTo::kReinforce,
       [](LearnerOptions& o, const std::string& v) { o.baseline = parse_baseline(v); },
       [](const LearnerOptions& o) { return nlohmann::json(to_string(o.baseline)); }},
      CHORUS_NUMBER_SETTING("baseline-value", baseline_value, AppliesTo::kReinforce,
                            "reinforce: b for constant, initial b for average (0)"),
      CHORUS_NUMBER_SETTING("baseline-rate", baseline_rate, AppliesTo::kReinforce,
                            "reinforce: running-average rate of the average baseline, (0, 1] (0.001)"),
      CHORUS_NUMBER_SETTING("critic-step", critic.step, AppliesTo::kActorCritic,
                            "critic, expected: value step size beta, (0, 1] (0.3)"),
      CHORUS_NUMBER_SETTING("rate-ratio", critic.rate_ratio, AppliesTo::kActorCritic,
                            "critic, expected: the average-reward estimate moves at eta * beta, eta in (0, 1] (0.1)"),
      CHORUS_NUMBER_SETTING("critic-lambda", critic.lambda, AppliesTo::kActorCritic,
                            "critic, expected: trace decay of the value trace, [0, 1] (0)"),
      CHORUS_NUMBER_SETTING("actor-lambda", actor_lambda, AppliesTo::kCritic,
                            "critic: trace decay of the actor's trace, [0, 1] (0)"),
      CHORUS_NUMBER_SETTING("actor-rms", actor_rms, AppliesTo::kActorCritic,
                            "critic, expected: RMSProp decay d of the per-parameter actor step, [0, 1) (0 = off)"),
      CHORUS_NUMBER_SETTING("actor-rms-eps", actor_rms_eps, AppliesTo::kActorCritic,
                            "critic, expected: epsilon of the RMSProp actor step, > 0 (1e-8)"),
      CHORUS_NUMBER_SETTING("alpha-decay", alpha_decay, AppliesTo::kActorCritic,
                            "critic, expected: the actor step size decays as alpha / (1 + t / tau), t = stream steps seen; "
                            "tau >= 0 (0 = off)"),
      CHORUS_NUMBER_SETTING("sigma-alpha-scale", sigma_alpha_scale, AppliesTo::kActorCritic,
                            "critic, expected: the actor step size of the policy's state-independent parameters (the "
                            "crawler's sigma) is this times alpha, (0, 1] (1)"),
      CHORUS_NUMBER_SETTING("other-policy-scale", other_policy_scale, AppliesTo::kCritic,
                            "critic: the actor's trace takes the eligibility of a step another task's policy "
                            "chose times this, [0, 1] (1 = every step alike; 0 = the shared stream reaches the "
                            "actor only through the critic)"),
      CHORUS_NUMBER_SETTING("other-step-scale", other_step_scale, AppliesTo::kActorCritic,
                            "critic, expected: the actor's step at a step another task's policy chose is this times alpha, "
                            "after the RMSProp normalization, [0, 1] (1 = every step alike)"),
      CHORUS_NUMBER_SETTING("other-step-from", other_step_from, AppliesTo::kActorCritic,
                            "critic, expected: the stream step from which --other-step-scale applies; before it every "
                            "step is alike, >= 0 (0 = from the start)"),
      CHORUS_NUMBER_SETTING("sigma-lift-at", sigma_lift_at, AppliesTo::kActorCritic,
                            "critic, expected: at this stream step, once, every policy spread (the crawler's sigma) "
                            "below --sigma-lift-to is raised to it, >= 0 (0 = off)"),
      CHORUS_NUMBER_SETTING("sigma-lift-to", sigma_lift_to, AppliesTo::kActorCritic,
                            "critic, expected: the spread --sigma-lift-at raises sigma to, a share of each action's "
                            "width, (0, 0.5] (0.05)"),
      CHORUS_NUMBER_SETTING("sigma-rms-eps", sigma_rms_eps, AppliesTo::kActorCritic,
                            "critic, expected: epsilon of the RMSProp actor step for those parameters, >= 0 (0 = "
                            "--actor-rms-eps)"),
      {"actor-rms-moment",
       "critic: mean square of the RMSProp actor step: plain (every step counts) | weighted (each step counts by "
       "its importance weight; needs (1 - actor-rms) * truncate <= 1) (plain)",
       AppliesTo::kCritic, [](LearnerOptions& o, const std::string& v) { o.actor_rms_moment = parse_rms_moment(v); },
       [](const LearnerOptions& o) { return nlohmann::json(to_string(o.actor_rms_moment)); }},
  };
  return settings;
}

#undef CHORUS_NUMBER_SETTING

namespace {

/// The off-policy differential actor-critic's values (preset critic, and recommended's base).
std::vector<PresetValue> critic_values() {
  return {{"estimator", "critic"},
          {"truncate", "1"},
          {"alpha", "0.015", "maze"},
          {"alpha", "0.006", "crawler"},
          {"actor-rms", "0.99", "crawler"},
          {"alpha", "0.006", "python"},
          {"actor-rms", "0.99", "python"},
          {"sigma-alpha-scale", "0.2", "python"},
          {"critic-step", "0.1"},
          {"rate-ratio", "0.1"},
          {"critic-lambda", "0.8"},
          {"actor-lambda", "0.5"}};
}

/// `base` with `more` after it (a later value of a setting overrides an earlier one).
std::vector<PresetValue> extended(std::vector<PresetValue> base, const std::vector<PresetValue>& more) {
  base.insert(base.end(), more.begin(), more.end());
  return base;
}

}  // namespace

const std::vector<Preset>& presets() {
  static const std::vector<Preset> presets = {
      {"paper", "the paper's Figure 1 with its settings (normalized step, gamma 0.9, baseline 0)", {}, {}},
      {"recommended",
       "the best measured: critic's values, and on the crawler's grid features the expected-gradient critic "
       "(critic-lambda 0.35, sigma-alpha-scale 0.05) with the actor's behavior spread in a tenth of the steps (sigma "
       "floor 0.01)",
       extended(critic_values(),
                {{"estimator", "expected", "crawler/grid"},
                 {"critic-lambda", "0.35", "crawler/grid"},
                 {"sigma-alpha-scale", "0.05", "crawler/grid"}}),
       {{"behavior-sigma-floor", "0.01", "crawler/grid"}, {"behavior-explore-share", "0.1", "crawler/grid"}}},
      {"critic",
       "off-policy differential actor-critic, importance weights truncated at 1, lambda-traces (recommended "
       "up to the twelfth crawler round; the maze's recommended)",
       critic_values(),
       {}},
  };
  return presets;
}

std::string preset_help() {
  std::string text;
  for (const Preset& preset : presets())
    text += std::string(text.empty() ? "" : " | ") + preset.name + ": " + preset.summary;
  return text;
}

const Preset& find_preset(const std::string& name) {
  std::string names;
  for (const Preset& preset : presets()) {
    if (name == preset.name) return preset;
    names += names.empty() ? preset.name : std::string(", ") + preset.name;
  }
  throw InputError("unknown preset '" + name + "' (expected one of: " + names + ")");
}

void apply_preset_spread(BehaviorSpreadOptions& spread, const std::string& env, const std::string& preset,
                         const std::vector<std::string>& given) {
  std::string applied;  // "--flag value" of each value taken, for a refusal of the spread they make
  for (const PresetValue& value : find_preset(preset).behavior) {
    if (!applies_in(value.env, env)) continue;
    bool known = false;
    BehaviorSpreadOptions::each_field(spread, [&](const Field& field, auto& target) {
      if (field.flag != std::string("--") + value.name) return;
      known = true;
      if (std::find(given.begin(), given.end(), field.key()) != given.end()) return;
      parse_field_text(field, value.value, target);
      applied += (applied.empty() ? "" : " ") + field.flag + " " + value.value;
    });
    CHORUS_DEMAND(known && *value.task == '\0', std::string("preset '") + preset + "' behavior value " + value.name);
  }
  if (applied.empty()) return;  // the enclosing config checks the spread as given
  check_fields(spread);           // a value out of range is named as such first
  try {
    spread.validate();
  } catch (const InputError& e) {
    throw InputError(std::string(e.what()) + " (preset '" + preset + "' sets " + applied + " for " + env +
                     "; give those flags to override it)");
  }
}

double default_alpha(const std::string& env) {
  for (const EnvFamily& family : env_families())
    if (family.name == env.substr(0, env.find('/'))) return family.default_alpha;
  return EnvFamily{}.default_alpha;  // an environment this build lacks: refused where it is built
}

namespace {

const LearnerSetting& find_setting(const std::string& name) {
  for (const LearnerSetting& setting : learner_settings())
    if (name == setting.name) return setting;
  throw InputError("unknown learner setting '" + name + "'");
}

bool applies(const LearnerSetting& setting, Estimator estimator) {
  switch (setting.applies) {
    case AppliesTo::kEvery: return true;
    case AppliesTo::kReinforce: return estimator == Estimator::kReinforce;
    case AppliesTo::kActorCritic: return estimator != Estimator::kReinforce;
    case AppliesTo::kCritic: return estimator == Estimator::kCritic;
  }
  return false;
}

/// The estimators a setting is for, as the refusal names them.
const char* estimators_of(AppliesTo applies) {
  switch (applies) {
    case AppliesTo::kReinforce: return "reinforce";
    case AppliesTo::kActorCritic: return "critic or expected";
    case AppliesTo::kCritic: return "critic";
    case AppliesTo::kEvery: break;
  }
  return "any";
}

}  // namespace

TaskSetting TaskSetting::parse(const std::string& text) {
  const std::size_t colon = text.find(':');
  const std::size_t equals = text.find('=', colon == std::string::npos ? 0 : colon);
  if (colon == 0 || colon == std::string::npos || equals == std::string::npos || equals == colon + 1)
    throw InputError("--task-setting '" + text + "' (expected TASK:NAME=VALUE, e.g. forward:alpha=0.009)");
  TaskSetting setting{text.substr(0, colon), text.substr(colon + 1, equals - colon - 1), text.substr(equals + 1)};
  try {
    find_setting(setting.name);
  } catch (const InputError& e) {
    throw InputError("--task-setting '" + text + "': " + e.what());
  }
  return setting;
}

namespace {

/// Applies preset `preset`'s values for `env` that are for task `task` ("": for every task).
void apply_preset(LearnerOptions& options, const Preset& preset, const std::string& env,
                  const std::string& task) {
  for (const PresetValue& value : preset.values)
    if (applies_in(value.env, env) && task == value.task)
      find_setting(value.name).apply(options, value.value);
}

/// Refuses a setting given explicitly that the resolved estimator does not use.
void check_applies(const std::string& name, const LearnerOptions& options, const std::string& preset) {
  const LearnerSetting& setting = find_setting(name);
  if (!applies(setting, options.estimator))
    throw InputError("--" + name + " is a setting of --estimator " + estimators_of(setting.applies) +
                     ", and preset '" + preset +
                     "' with these flags uses --estimator " + to_string(options.estimator));
}

}  // namespace

LearnerOptions resolve_learner_options(const std::string& env, const std::string& preset_name,
                                       const std::vector<std::pair<std::string, std::string>>& explicit_settings,
                                       const std::string& task, const std::vector<TaskSetting>& task_settings) {
  return resolve_learner_options(env, find_preset(preset_name), explicit_settings, task, task_settings);
}

LearnerOptions resolve_learner_options(const std::string& env, const Preset& preset,
                                       const std::vector<std::pair<std::string, std::string>>& explicit_settings,
                                       const std::string& task, const std::vector<TaskSetting>& task_settings) {
  LearnerOptions options;
  options.alpha = default_alpha(env);
  options.preset = preset.name;
  apply_preset(options, preset, env, "");
  if (!task.empty()) apply_preset(options, preset, env, task);
  for (const auto& [name, value] : explicit_settings) find_setting(name).apply(options, value);
  for (const TaskSetting& given : task_settings)
    if (given.task == task) find_setting(given.name).apply(options, given.value);
  for (const auto& given : explicit_settings) check_applies(given.first, options, preset.name);
  for (const TaskSetting& given : task_settings)
    if (given.task == task) check_applies(given.name, options, preset.name);
  options.validate();
  return options;
}

std::vector<std::string> tasks_named(const std::string& env, const std::string& preset_name,
                                     const std::vector<TaskSetting>& task_settings) {
  std::vector<std::string> tasks;
  auto add = [&tasks](const std::string& task) {
    if (!task.empty() && std::find(tasks.begin(), tasks.end(), task) == tasks.end()) tasks.push_back(task);
  };
  for (const PresetValue& value : find_preset(preset_name).values)
    if (applies_in(value.env, env)) add(value.task);
  for (const TaskSetting& given : task_settings) add(given.task);
  return tasks;
}

void check_tasks_named(const std::string& env, const std::string& preset,
                       const std::vector<TaskSetting>& task_settings, const std::vector<std::string>& tasks) {
  for (const std::string& task : tasks_named(env, preset, task_settings))
    if (std::find(tasks.begin(), tasks.end(), task) == tasks.end())
      throw InputError("--task-setting: task '" + task + "' is not one of the environment's tasks (expected one of: " +
                       join_commas(tasks) + ")");
}

std::map<std::string, LearnerOptions> resolve_task_options(
    const std::string& env, const std::string& preset,
    const std::vector<std::pair<std::string, std::string>>& explicit_settings,
    const std::vector<TaskSetting>& task_settings, const std::vector<std::string>& tasks) {
  check_tasks_named(env, preset, task_settings, tasks);
  const nlohmann::json common =
      settings_json(resolve_learner_options(env, preset, explicit_settings, "", task_settings));
  std::map<std::string, LearnerOptions> own;
  for (const std::string& task : tasks) {
    LearnerOptions options = resolve_learner_options(env, preset, explicit_settings, task, task_settings);
    if (settings_json(options) != common) own.emplace(task, std::move(options));
  }
  return own;
}

nlohmann::json settings_json(const LearnerOptions& options) {
  nlohmann::json j = nlohmann::json::object();
  j["preset"] = options.preset;
  for (const LearnerSetting& setting : learner_settings())
    if (applies(setting, options.estimator)) j[setting.name] = setting.get(options);
  return j;
}

}  // namespace chorus
