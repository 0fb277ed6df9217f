// check_range, the config field lists (flags, ranges, JSON from one list) and DdsFlags.
#include <catch2/catch.hpp>

#include <CLI/CLI.hpp>
#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "chorus/cli_options.hpp"

using namespace chorus;

namespace {

std::string error_of(double value, double lo, double hi, RangeEnds ends, const std::string& unit = "") {
  try {
    check_range("--x", value, lo, hi, ends, unit);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("check_range: values inside pass, the ends as asked", "[check_range]") {
  CHECK(error_of(0, 0, 1, RangeEnds::kClosed).empty());
  CHECK(error_of(1, 0, 1, RangeEnds::kClosed).empty());
  CHECK(error_of(1, 0, 1, RangeEnds::kOpenLow).empty());
  CHECK(error_of(0, 0, 1, RangeEnds::kOpenHigh).empty());
}

TEST_CASE("check_range: values outside name the flag, the value and the interval", "[check_range]") {
  CHECK(error_of(0, 0, 3600, RangeEnds::kOpenLow, "seconds") == "--x 0 is out of range (0, 3600] seconds");
  CHECK(error_of(1, 0, 1, RangeEnds::kOpenHigh) == "--x 1 is out of range [0, 1)");
  CHECK(error_of(-0.5, 0, 1, RangeEnds::kClosed) == "--x -0.5 is out of range [0, 1]");
  CHECK(error_of(std::numeric_limits<double>::quiet_NaN(), 0, 1, RangeEnds::kClosed) ==
        "--x nan is out of range [0, 1]");
}

TEST_CASE("DdsFlags: domain, status period, data sharing and profiles are checked", "[check_range]") {
  DdsFlags flags;
  flags.profiles = std::string(CHORUS_SOURCE_DIR) + "/deploy/qos/chorus-udp.xml";
  CHECK_NOTHROW(flags.validate(232));
  flags.domain = 233;
  CHECK_THROWS_WITH(flags.validate(232), "--domain 233 is out of range [0, 232]");
  flags.domain = 0;
  flags.status_period = 0;
  CHECK_THROWS_WITH(flags.validate(232), "--status-period 0 is out of range (0, 3600] seconds");
  flags.status_period = 1;
  CHECK_FALSE(flags.data_sharing_allowed());
  flags.data_sharing = "on";
  CHECK_THROWS_WITH(flags.validate(232), "--data-sharing 'on' (expected auto or off)");
  flags.data_sharing = "auto";
  CHECK_NOTHROW(flags.validate(232));
  CHECK(flags.data_sharing_allowed());
  flags.profiles = "/nonexistent.xml";
  CHECK_THROWS_WITH(flags.validate(232), "--profiles '/nonexistent.xml' is not a readable file");
}

TEST_CASE("check_range: no upper bound prints an open end", "[check_range]") {
  CHECK(error_of(0, 1, kNoMax, RangeEnds::kClosed) == "--x 0 is out of range [1, inf)");
  CHECK(error_of(1e300, 1, kNoMax, RangeEnds::kClosed).empty());
}

namespace {

/// A config struct with its fields listed once, as the services' configs do.
struct ToyConfig {
  std::uint64_t every = 5;
  double period = 1.0;
  std::string name;
  bool quiet = false;
  LearnerFlags learner;

  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    visit(Field("--every", "steps").at_least(1), c.every);
    visit(Field("--period", "seconds").in(0.0, 10.0, RangeEnds::kOpenLow, "seconds"), c.period);
    visit(Field("--name", "a name").no_default().needed(), c.name);
    visit(Field("--quiet", "no output"), c.quiet);
    visit(Field("--preset", "").as("learner"), c.learner);
  }
};

int parse(CLI::App& app, std::vector<std::string> args) {
  args.insert(args.begin(), "toy");
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    return e.get_exit_code();
  }
  return 0;
}

}  // namespace

TEST_CASE("config fields: flags, ranges and JSON derive from one list", "[check_range]") {
  ToyConfig config;
  CLI::App app{"toy"};
  add_config_flags(app, config);
  REQUIRE(parse(app, {"--every", "7", "--period", "2.5", "--name", "x", "--quiet", "--alpha", "0.5"}) == 0);
  CHECK(config.every == 7);
  CHECK(config.period == 2.5);
  CHECK(config.name == "x");
  CHECK(config.quiet);
  REQUIRE(config.learner.given.size() == 1);
  CHECK(config.learner.given[0] == std::pair<std::string, std::string>("alpha", "0.5"));
  CHECK_NOTHROW(check_fields(config));

  const nlohmann::json j = fields_json(config);
  CHECK(j.size() == 5);
  CHECK(j.at("every") == 7);
  CHECK(j.at("period") == 2.5);
  CHECK(j.at("name") == "x");
  CHECK(j.at("quiet") == true);
  CHECK(j.at("learner").at("alpha") == "0.5");
  CHECK(j.at("learner").at("preset") == "paper");

  config.period = 0;
  CHECK_THROWS_WITH(check_fields(config), "--period 0 is out of range (0, 10] seconds");
  config.every = 0;  // the first field of the list is checked first
  CHECK_THROWS_WITH(check_fields(config), "--every 0 is out of range [1, inf)");
}

TEST_CASE("config fields: a needed flag is required, the JSON key follows the flag", "[check_range]") {
  ToyConfig config;
  CLI::App app{"toy"};
  add_config_flags(app, config);
  CHECK(parse(app, {"--every", "3"}) != 0);  // --name missing
  CHECK(Field("--crawler-config", "").key() == "crawler_config");
  CHECK(Field("--maze", "").as("maze_file").key() == "maze_file");
}

namespace {

/// Fields of every type assign_fields reads from text.
struct TextConfig {
  std::uint64_t every = 5;
  unsigned jobs = 1;
  double period = 1.0;
  std::string name;
  bool quiet = false;
  std::vector<std::string> methods{"a", "b"};

  template <class Self, class Visit>
  static void each_field(Self& c, Visit&& visit) {
    visit(Field("--every", "steps"), c.every);
    visit(Field("--jobs", "threads"), c.jobs);
    visit(Field("--period", "seconds"), c.period);
    visit(Field("--name", "a name"), c.name);
    visit(Field("--quiet", "no output"), c.quiet);
    visit(Field("--methods", "a list"), c.methods);
  }
};

std::string assign_error(const std::string& key, const std::string& text) {
  TextConfig config;
  try {
    assign_fields(config, {{key, text}});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST_CASE("config fields: assigned from text by key, in the order given", "[check_range]") {
  TextConfig config;
  assign_fields(config, {{"every", "18446744073709551615"}, {"jobs", "3"}, {"period", "0.1"}, {"name", "x y"},
                         {"quiet", "true"}, {"methods", "c,,d"}, {"jobs", "4"}});
  CHECK(config.every == std::numeric_limits<std::uint64_t>::max());
  CHECK(config.jobs == 4);  // the later one wins
  CHECK(config.period == 0.1);
  CHECK(config.name == "x y");
  CHECK(config.quiet);
  CHECK(config.methods == std::vector<std::string>{"c", "d"});
  CHECK(split_commas(join_commas({"p", "q"})) == std::vector<std::string>{"p", "q"});
}

TEST_CASE("config fields: text that does not spell the field's type is refused, naming it", "[check_range]") {
  CHECK(assign_error("every", "-1") == "--every '-1' is not a whole number in [0, 18446744073709551615]");
  CHECK(assign_error("every", "18446744073709551616") ==
        "--every '18446744073709551616' is not a whole number in [0, 18446744073709551615]");
  CHECK(assign_error("every", "1.5") == "--every '1.5' is not a whole number in [0, 18446744073709551615]");
  CHECK(assign_error("jobs", "4294967296") == "--jobs '4294967296' is not a whole number in [0, 4294967295]");
  CHECK(assign_error("period", "0.1s") == "--period '0.1s' is not a number");
  CHECK(assign_error("period", "") == "--period '' is not a number");
  CHECK(assign_error("quiet", "yes") == "--quiet 'yes' is not true or false");
  CHECK(assign_error("evry", "1") == "unknown option 'evry' (expected one of every, jobs, period, name, quiet, methods)");
  CHECK(assign_error("name", "").empty());
}
