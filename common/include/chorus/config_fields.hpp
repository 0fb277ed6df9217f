#pragma once
// Config fields listed once (docs/design.md §3): each config struct names its fields in one
// static each_field(self, visit), and its flags (common/cli: add_config_flags), range checks
// (check_fields) and JSON (fields_json) derive from that list.
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>
#include <cstdint>

#include "chorus/environment.hpp"
#include "chorus/registry.hpp"

namespace chorus {

/// Which ends of a check_range interval belong to it.
enum class RangeEnds {
  kClosed,    ///< [lo, hi]
  kOpenLow,   ///< (lo, hi]
  kOpenHigh,  ///< [lo, hi)
};

/// No upper bound: check_range(flag, v, lo, kNoMax) accepts every finite v >= lo ("[lo, inf)").
inline constexpr double kNoMax = std::numeric_limits<double>::infinity();

/// Throws InputError "FLAG VALUE is out of range [LO, HI]" (with `unit` after it when given)
/// unless `value` lies in the interval; NaN lies in none. The one format of range errors.
void check_range(const std::string& flag, double value, double lo, double hi, RangeEnds ends = RangeEnds::kClosed,
                 const std::string& unit = "");

/// The accepted interval of a numeric field (checked with check_range).
struct FieldRange {
  double lo = 0.0;                      ///< lower end
  double hi = kNoMax;                   ///< upper end (kNoMax: none)
  RangeEnds ends = RangeEnds::kClosed;  ///< which ends belong to it
  std::string unit;                     ///< printed after the interval ("seconds")
};

/// One config field as its struct's each_field lists it: flag, help, range, JSON key.
struct Field {
  std::string flag;                  ///< "--switch-every"
  std::string help;                  ///< the flag's help text
  std::optional<FieldRange> range;   ///< checked by check_fields
  bool show_default = true;          ///< --help shows the default value
  bool required = false;             ///< the flag must be given
  std::string json_key;              ///< empty: the flag without "--", '-' read as '_'
  bool comma_list = false;           ///< a list flag also splits "a,b,c" into items

  /// A field with its flag and help.
  Field(std::string flag_name, std::string help_text) : flag(std::move(flag_name)), help(std::move(help_text)) {}
  /// Accepts [lo, hi] (or the ends given) only.
  Field&& in(double lo, double hi, RangeEnds ends = RangeEnds::kClosed, std::string unit = "") && {
    range = FieldRange{lo, hi, ends, std::move(unit)};
    return std::move(*this);
  }
  /// Accepts [lo, inf) only.
  Field&& at_least(double lo) && { return std::move(*this).in(lo, kNoMax); }
  /// --help shows no default.
  Field&& no_default() && {
    show_default = false;
    return std::move(*this);
  }
  /// The flag must be given.
  Field&& needed() && {
    required = true;
    return std::move(*this);
  }
  /// A list flag whose value may be comma-separated ("--methods a,b").
  Field&& commas() && {
    comma_list = true;
    return std::move(*this);
  }
  /// The JSON key is `key`, not the flag's name.
  Field&& as(std::string key) && {
    json_key = std::move(key);
    return std::move(*this);
  }
  /// The JSON key ("--switch-every" -> "switch_every" unless as() gave another).
  std::string key() const;
};

/// Checks the range of every numeric field of `config` that has one, in list order.
template <class Config>
void check_fields(const Config& config) {
  Config::each_field(config, [](const Field& field, const auto& value) {
    using T = std::decay_t<decltype(value)>;
    if constexpr (std::is_arithmetic_v<T>)
      if (field.range)
        check_range(field.flag, static_cast<double>(value), field.range->lo, field.range->hi, field.range->ends,
                    field.range->unit);
  });
}

/// Every field of `config` as one JSON object, keyed by Field::key().
template <class Config>
nlohmann::json fields_json(const Config& config) {
  nlohmann::json j = nlohmann::json::object();
  Config::each_field(config, [&j](const Field& field, const auto& value) { j[field.key()] = value; });
  return j;
}

/// Splits "a,b,,c" into {"a", "b", "c"} (empty items dropped).
std::vector<std::string> split_commas(const std::string& text);
/// Joins {"a", "b"} into "a,b" (split_commas' inverse for non-empty items).
std::string join_commas(const std::vector<std::string>& items);

/// Reads `text` into a field's value: a number spelled whole (an unsigned field refuses a
/// sign), true/false, a string as is, a list comma-separated. Throws InputError "FLAG 'TEXT'
/// is not ..." naming what was expected.
void parse_field_text(const Field& field, const std::string& text, std::string& value);
void parse_field_text(const Field& field, const std::string& text, std::vector<std::string>& value);
void parse_field_text(const Field& field, const std::string& text, bool& value);
void parse_field_text(const Field& field, const std::string& text, double& value);
void parse_field_text(const Field& field, const std::string& text, std::uint64_t& value);
void parse_field_text(const Field& field, const std::string& text, unsigned& value);

/// Sets the fields of `config` named by key (Field::key(), e.g. "eval_every") from text, in
/// the order given (the keyword arguments of the Python module). An unknown key throws
/// InputError naming it and the known ones.
template <class Config>
void assign_fields(Config& config, const std::vector<std::pair<std::string, std::string>>& given) {
  for (const auto& [key, text] : given) {
    bool known = false;
    std::string keys;
    Config::each_field(config, [&, key = key, text = text](const Field& field, auto& value) {
      keys += (keys.empty() ? "" : ", ") + field.key();
      if (field.key() != key) return;
      parse_field_text(field, text, value);
      known = true;
    });
    if (!known) throw InputError("unknown option '" + key + "' (expected one of " + keys + ")");
  }
}

/// The fields of EnvOptions (--env --maze --features --crawler-config).
template <class Self, class Visit>
void each_env_field(Self& options, Visit&& visit) {
  visit(Field("--env", "environment: " + supported_envs()), options.env);
  visit(Field("--maze", "maze file (default: envs/kimura24.maze in the data directory)").no_default(), options.maze_file);
  visit(Field("--features", "crawler feature map: broad | grid"), options.features);
  visit(Field("--crawler-config", "crawler YAML of physical constants (default: built in)").no_default(),
        options.crawler_file);
}

}  // namespace chorus
