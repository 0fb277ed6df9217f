#include "chorus/cli_options.hpp"

#include "chorus/data_dir.hpp"
#include "chorus/version.hpp"

#include <iostream>
#include <sstream>

namespace chorus {

LearnerOptions LearnerFlags::resolve(const std::string& env, const std::string& task) const {
  return resolve_learner_options(env, preset, given, task, task_settings);
}

void LearnerFlags::check_tasks(const std::string& env, const std::vector<std::string>& tasks) const {
  check_tasks_named(env, preset, task_settings, tasks);
}

nlohmann::json LearnerFlags::given_json() const {
  nlohmann::json j = nlohmann::json::object();
  j["preset"] = preset;
  for (const auto& [name, value] : given) j[name] = value;
  for (const TaskSetting& setting : task_settings) j["task_settings"][setting.task][setting.name] = setting.value;
  return j;
}

void add_learner_flags(CLI::App& app, LearnerFlags& flags) {
  app.add_option("--preset", flags.preset, "learner preset, overridden by the flags given: " + preset_help())
      ->capture_default_str();
  for (const LearnerSetting& setting : learner_settings()) {
    const std::string name = setting.name;
    app.add_option_function<std::string>(
        "--" + name, [&flags, name](const std::string& value) { flags.given.emplace_back(name, value); },
        setting.help);
  }
  app.add_option_function<std::vector<std::string>>(
         "--task-setting",
         [&flags](const std::vector<std::string>& texts) {
           try {
             for (const std::string& text : texts) flags.task_settings.push_back(TaskSetting::parse(text));
           } catch (const InputError& e) {
             throw CLI::ValidationError(e.what());  // a parse error: exit code 2, as every bad flag
           }
         },
         "a learner setting for one task's learner only, TASK:NAME=VALUE (e.g. forward:alpha=0.009; NAME is one of "
         "the learner flags above without its --); it overrides the preset and those flags for that task; repeatable")
      ->take_all();
}

void add_env_flags(CLI::App& app, EnvOptions& options) {
  each_env_field(options, [&app](const Field& field, auto& value) { add_field_flag(app, field, value); });
}

void add_field_flag(CLI::App& app, const Field&, LearnerFlags& flags) { add_learner_flags(app, flags); }

void add_field_flag(CLI::App& app, const Field& field, std::vector<std::string>& list) {
  CLI::Option* option = app.add_option(field.flag, list, field.help);
  if (field.comma_list) option->delimiter(',');
  if (field.show_default) option->capture_default_str();
  if (field.required) option->required();
}

std::optional<long> parse_whole_integer(const std::string& text) {
  std::size_t used = 0;
  long value = 0;
  try {
    value = std::stol(text, &used);
  } catch (const std::exception&) {
    return std::nullopt;
  }
  if (used != text.size()) return std::nullopt;
  return value;
}

namespace {

/// CLI11 2.1 reads "-1" into a 64-bit unsigned option as 2^64 - 1 (`--steps -1`: a run without
/// end): every unsigned option of `app` and its subcommands refuses a negative value.
void refuse_negative_unsigned(CLI::App& app) {
  static const CLI::Validator not_negative(
      [](std::string& value) {
        const auto first = value.find_first_not_of(" \t");
        return first != std::string::npos && value[first] == '-' ? value + " is out of range (expected >= 0)"
                                                                 : std::string();
      },
      "", "not negative");
  for (CLI::Option* option : app.get_options())
    if (option->get_type_name() == "UINT") option->check(not_negative);
  for (CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; })) refuse_negative_unsigned(*sub);
}

}  // namespace

int run_cli(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  const std::string name = app.get_name();
  refuse_negative_unsigned(app);
  app.set_version_flag("--version", version_text(name), "print the chorus version, git revision and Fast DDS version");
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    std::cerr << name << ": error: " << e.what() << "\n(run " << name << " --help for the accepted flags)\n";
    return kExitBadInput;
  }
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << name << ": error: " << e.what() << '\n';
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << name << ": fatal: " << e.what() << '\n';
    return 1;
  }
}

}  // namespace chorus

// Shared DDS flags (issue 14).
#include <filesystem>

namespace chorus {

void DdsFlags::validate(int max_domain) const {
  check_range("--domain", domain, 0, max_domain);
  check_fields(*this);
  if (data_sharing != "auto" && data_sharing != "off")
    throw InputError("--data-sharing '" + data_sharing + "' (expected auto or off)");
  check_profiles_file("--profiles", profiles);
}

void add_dds_flags(CLI::App& app, DdsFlags& flags) { add_config_flags(app, flags); }

}  // namespace chorus
