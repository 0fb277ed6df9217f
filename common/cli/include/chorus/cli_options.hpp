#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "chorus/config_fields.hpp"
#include "chorus/learner.hpp"
#include "chorus/learner_settings.hpp"
#include "chorus/registry.hpp"

namespace chorus {

/// Exit code for bad input: unknown flags, out-of-range values, malformed files.
constexpr int kExitBadInput = 2;

/// The learner flags as given: the preset and each setting given explicitly, in order.
struct LearnerFlags {
  std::string preset = "paper";                                ///< --preset
  std::vector<std::pair<std::string, std::string>> given;      ///< (setting name, text) per flag given
  std::vector<TaskSetting> task_settings;                      ///< --task-setting TASK:NAME=VALUE, in order

  /// LearnerOptions for environment `env` and the learner of task `task` (empty: of no task in
  /// particular; see resolve_learner_options); throws InputError.
  LearnerOptions resolve(const std::string& env, const std::string& task = "") const;
  /// Throws InputError for a task the preset or a --task-setting names that is not in `tasks`
  /// (check_tasks_named).
  void check_tasks(const std::string& env, const std::vector<std::string>& tasks) const;
  /// The preset and the flags given, as JSON (what --dump-config prints before an env is known).
  nlohmann::json given_json() const;
};

/// Adds --preset and one flag per learner setting (learner_settings(): --estimator --alpha
/// --truncate --gamma --step --baseline ... --actor-lambda).
void add_learner_flags(CLI::App& app, LearnerFlags& flags);

/// Adds --env --maze --features --crawler-config.
void add_env_flags(CLI::App& app, EnvOptions& options);

/// The integer that all of `text` spells (e.g. "42", "-7"), or nullopt ("", "4x", "1e3",
/// out of long's range).
std::optional<long> parse_whole_integer(const std::string& text);

/// Parses argv into `app` and runs `body`: --help and --version (version_text) exit 0; a parse error or an InputError
/// thrown by `body` prints "NAME: error: ..." and returns kExitBadInput; other exceptions
/// print and return 1.
int run_cli(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

}  // namespace chorus

// Flags derived from the config structs' field lists (chorus/config_fields.hpp) and the DDS flags.
namespace chorus {

/// Registers `field` as a flag of `app` bound to `value` (a bool: a flag without value).
template <class T>
void add_field_flag(CLI::App& app, const Field& field, T& value) {
  CLI::Option* option = nullptr;
  if constexpr (std::is_same_v<T, bool>)
    option = app.add_flag(field.flag, value, field.help);
  else
    option = app.add_option(field.flag, value, field.help);
  if (field.show_default) option->capture_default_str();
  if (field.required) option->required();
}

/// A list field: a flag taking one or more values (each also split at commas when the field
/// says commas()).
void add_field_flag(CLI::App& app, const Field& field, std::vector<std::string>& list);

/// The learner settings' field: add_learner_flags (--preset and one flag per setting).
void add_field_flag(CLI::App& app, const Field& field, LearnerFlags& flags);

/// One flag per field of `config` (Config::each_field), in list order.
template <class Config>
void add_config_flags(CLI::App& app, Config& config) {
  Config::each_field(config, [&app](const Field& field, auto& value) { add_field_flag(app, field, value); });
}

/// The keys (Field::key()) of the fields of `config` whose flags `app` was given.
template <class Config>
std::vector<std::string> given_field_keys(const CLI::App& app, const Config& config) {
  std::vector<std::string> keys;
  Config::each_field(config, [&](const Field& field, const auto&) {
    if (app.count(field.flag) > 0) keys.push_back(field.key());
  });
  return keys;
}

/// JSON of the learner settings' field: the preset and the flags given.
inline void to_json(nlohmann::json& j, const LearnerFlags& flags) { j = flags.given_json(); }

/// The DDS flags every service takes.
struct DdsFlags {
  int domain = 0;               ///< --domain: DDS domain id
  std::string profiles;         ///< --profiles: Fast DDS XML profiles file
  double status_period = 1.0;   ///< --status-period: seconds between status samples, (0, 3600]
  std::string system;           ///< --system: the system's own DDS partitions; empty: the unnamed system
  std::string data_sharing = "off";  ///< --data-sharing: "auto" or "off" (the transition stream)

  /// Throws InputError for a domain outside 0..max_domain, a status period outside (0, 3600],
  /// a --data-sharing other than auto or off, or an unreadable profiles file.
  void validate(int max_domain) const;
  /// True for --data-sharing auto (dds::ParticipantConfig::data_sharing).
  bool data_sharing_allowed() const { return data_sharing != "off"; }

  /// The fields every DDS process takes (the services and chorus-record): visit(Field, value&) each.
  template <class Self, class Visit>
  static void each_link_field(Self& self, Visit&& visit) {
    visit(Field("--domain", "DDS domain id, 0..232"), self.domain);
    visit(Field("--profiles", "Fast DDS XML profiles file"), self.profiles);
    visit(Field("--status-period", "seconds between status samples and log lines")
              .in(0.0, 3600.0, RangeEnds::kOpenLow, "seconds"),
          self.status_period);
    visit(Field("--system",
                "system name: every topic in the system's own DDS partitions, so unrelated systems on one domain "
                "never match (empty: the unnamed system)"),
          self.system);
  }

  /// The fields, once: each_link_field's, then --data-sharing (the services' transition stream).
  template <class Self, class Visit>
  static void each_field(Self& self, Visit&& visit) {
    each_link_field(self, visit);
    visit(Field("--data-sharing",
                "off | auto (Fast DDS data sharing of transition batches that fit the bounded type, same host; "
                "docs/performance.md)"),
          self.data_sharing);
  }
};

/// Adds --domain, --profiles, --status-period, --system and --data-sharing.
void add_dds_flags(CLI::App& app, DdsFlags& flags);

}  // namespace chorus
