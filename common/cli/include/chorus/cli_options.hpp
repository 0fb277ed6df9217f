#pragma once
#include <CLI/CLI.hpp>
#include <functional>
#include <optional>
#include <string>
#include <vector>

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

  /// LearnerOptions for environment `env` (preset, then the flags; see
  /// resolve_learner_options); throws InputError.
  LearnerOptions resolve(const std::string& env) const;
  /// The preset and the flags given, as JSON (what --dump-config prints before an env is known).
  nlohmann::json given_json() const;
};

/// Adds --preset and one flag per learner setting (learner_settings(): --estimator --alpha
/// --truncate --gamma --step --baseline ... --actor-lambda).
void add_learner_flags(CLI::App& app, LearnerFlags& flags);

/// Adds --env --maze --features --crawler-config.
void add_env_flags(CLI::App& app, EnvOptions& options);

/// Splits "a,b,,c" into {"a", "b", "c"} (empty items dropped).
std::vector<std::string> split_commas(const std::string& text);

/// The integer that all of `text` spells (e.g. "42", "-7"), or nullopt ("", "4x", "1e3",
/// out of long's range).
std::optional<long> parse_whole_integer(const std::string& text);

/// Parses argv into `app` and runs `body`: --help exits 0; a parse error or an InputError
/// thrown by `body` prints "NAME: error: ..." and returns kExitBadInput; other exceptions
/// print and return 1.
int run_cli(CLI::App& app, int argc, char** argv, const std::function<int()>& body);

}  // namespace chorus

// Shared range checks and DDS flags (issue 14; appended here to keep merges with issue 12 clean).
namespace chorus {

/// Which ends of a check_range interval belong to it.
enum class RangeEnds {
  kClosed,    ///< [lo, hi]
  kOpenLow,   ///< (lo, hi]
  kOpenHigh,  ///< [lo, hi)
};

/// Throws InputError "FLAG VALUE is out of range [LO, HI]" (with `unit` after it when given)
/// unless `value` lies in the interval; NaN lies in none.
void check_range(const std::string& flag, double value, double lo, double hi, RangeEnds ends = RangeEnds::kClosed,
                 const std::string& unit = "");

/// The DDS flags every service takes.
struct DdsFlags {
  int domain = 0;               ///< --domain: DDS domain id
  std::string profiles;         ///< --profiles: Fast DDS XML profiles file
  double status_period = 1.0;   ///< --status-period: seconds between status samples, (0, 3600]
  std::string system;           ///< --system: the system's own DDS partitions; empty: the unnamed system

  /// Throws InputError for a domain outside 0..max_domain, an unreadable profiles file or a
  /// status period outside (0, 3600].
  void validate(int max_domain) const;
};

/// Adds --domain, --profiles, --status-period and --system.
void add_dds_flags(CLI::App& app, DdsFlags& flags);

}  // namespace chorus
