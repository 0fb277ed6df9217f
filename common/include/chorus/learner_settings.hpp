#pragma once
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "chorus/learner.hpp"

namespace chorus {

struct BehaviorSpreadOptions;

/// Which estimators a learner setting means something for.
enum class AppliesTo {
  kEvery,        ///< every estimator
  kReinforce,    ///< the paper's Figure 1 only
  kActorCritic,  ///< both actor-critics: critic and expected
  kCritic,       ///< the state-value critic only (its traces and importance-weighted actor)
};

/// One learner option as a named setting: the flag --NAME of every program that learns, a
/// preset's key, and a key of the resolved settings in result files. Listed once, here.
struct LearnerSetting {
  const char* name;     ///< e.g. "alpha" (the flag is --alpha)
  const char* help;     ///< one line for --help, with the accepted range
  AppliesTo applies;    ///< a setting given for another estimator is refused
  void (*apply)(LearnerOptions& options, const std::string& value);  ///< parses and sets; throws InputError
  nlohmann::json (*get)(const LearnerOptions& options);              ///< the value in force
};

/// Every learner setting, in --help order.
const std::vector<LearnerSetting>& learner_settings();

/// One value of a preset: setting `name` = `value`, for environment `env` only when not empty
/// (a name, "crawler", for every variant of it, or one variant, "crawler/grid": preset_scope),
/// and for the learner of task `task` only when not empty (it then overrides the preset's value
/// for every task).
struct PresetValue {
  const char* name;
  const char* value;
  const char* env = "";
  const char* task = "";
};

/// A learner setting given for one task's learner only (--task-setting TASK:NAME=VALUE): it
/// overrides the preset and the flags given for every task.
struct TaskSetting {
  std::string task;
  std::string name;
  std::string value;
  /// Parses "TASK:NAME=VALUE" (NAME a learner setting); throws InputError naming the text and
  /// the expected form.
  static TaskSetting parse(const std::string& text);
};

/// A named, complete configuration of the learners and the actor's behavior spread (flags
/// given explicitly override its values).
struct Preset {
  const char* name;
  const char* summary;              ///< one line: what it is
  std::vector<PresetValue> values;  ///< learner settings, on top of the paper's defaults
  /// The actor's behavior spread (BehaviorSpreadOptions: each name is its flag without "--",
  /// e.g. "behavior-explore-share"), for every task alike (PresetValue::task stays empty);
  /// chorus-experiment and chorus-actor take it (apply_preset_spread).
  std::vector<PresetValue> behavior;
};

/// Every preset; the first is the default ("paper").
const std::vector<Preset>& presets();
/// Every preset as "NAME: SUMMARY | NAME: SUMMARY" (for --help).
std::string preset_help();
/// The preset called `name`; throws InputError naming the accepted ones.
const Preset& find_preset(const std::string& name);

/// Sets each field of `spread` that preset `preset` gives a value for environment `env`, except
/// those whose key (Field::key(), e.g. "behavior_sigma_floor") is in `given` (set explicitly:
/// they override the preset). Throws InputError for an unknown preset, or for a spread the
/// result refuses (BehaviorSpreadOptions::validate), naming the preset's values taken.
void apply_preset_spread(BehaviorSpreadOptions& spread, const std::string& env, const std::string& preset,
                         const std::vector<std::string>& given);

// In the functions below `env` is a preset scope (preset_scope: "maze", "crawler/grid"); a value
// for a bare environment name applies to each of its variants, one for a variant to it only.

/// The paper's step size for an environment: its EnvFamily::default_alpha (0.01 maze, 0.02 crawler).
double default_alpha(const std::string& env);

/// Learner options for environment `env` and the learner of task `task` (empty: a learner of no
/// task in particular): the paper's defaults, then preset `preset`'s values for every task, then
/// its values for `task`, then `explicit_settings` (name, value) in order, then those of
/// `task_settings` that name `task`. Throws InputError for an unknown setting, a bad value, or
/// an explicit setting the resolved estimator does not use (it names both).
LearnerOptions resolve_learner_options(const std::string& env, const std::string& preset,
                                       const std::vector<std::pair<std::string, std::string>>& explicit_settings,
                                       const std::string& task = "",
                                       const std::vector<TaskSetting>& task_settings = {});

/// resolve_learner_options with preset `preset` itself (any preset, e.g. one a test builds).
LearnerOptions resolve_learner_options(const std::string& env, const Preset& preset,
                                       const std::vector<std::pair<std::string, std::string>>& explicit_settings,
                                       const std::string& task, const std::vector<TaskSetting>& task_settings);

/// The tasks preset `preset` (for environment `env`) and `task_settings` name, each once, in
/// the order first named.
std::vector<std::string> tasks_named(const std::string& env, const std::string& preset,
                                     const std::vector<TaskSetting>& task_settings);

/// Throws InputError for a task the preset (for `env`) or `task_settings` names that is not in
/// `tasks` (an environment's reward channels), naming them.
void check_tasks_named(const std::string& env, const std::string& preset,
                       const std::vector<TaskSetting>& task_settings, const std::vector<std::string>& tasks);

/// Each task of `tasks` (an environment's reward channels) whose options differ from the ones
/// resolved for no task in particular, with its own options (resolve_learner_options for it).
/// Throws InputError as check_tasks_named does.
std::map<std::string, LearnerOptions> resolve_task_options(
    const std::string& env, const std::string& preset,
    const std::vector<std::pair<std::string, std::string>>& explicit_settings,
    const std::vector<TaskSetting>& task_settings, const std::vector<std::string>& tasks);

/// The settings in force for `options`' estimator, as a JSON object {name: value} (with
/// "preset"), for summary.json, learner outputs and status.
nlohmann::json settings_json(const LearnerOptions& options);

}  // namespace chorus
