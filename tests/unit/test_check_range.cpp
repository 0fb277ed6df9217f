// check_range and DdsFlags (chorus_cli): the shared range errors of the flags.
#include <catch2/catch.hpp>

#include <limits>
#include <string>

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

TEST_CASE("DdsFlags: domain, status period and profiles are checked", "[check_range]") {
  DdsFlags flags;
  flags.profiles = std::string(CHORUS_SOURCE_DIR) + "/deploy/qos/chorus-udp.xml";
  CHECK_NOTHROW(flags.validate(232));
  flags.domain = 233;
  CHECK_THROWS_WITH(flags.validate(232), "--domain 233 is out of range [0, 232]");
  flags.domain = 0;
  flags.status_period = 0;
  CHECK_THROWS_WITH(flags.validate(232), "--status-period 0 is out of range (0, 3600] seconds");
  flags.status_period = 1;
  flags.profiles = "/nonexistent.xml";
  CHECK_THROWS_WITH(flags.validate(232), "--profiles '/nonexistent.xml' is not a readable file");
}
