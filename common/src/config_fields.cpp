#include "chorus/config_fields.hpp"

#include <cmath>
#include <cstdio>

namespace chorus {
namespace {

std::string number_text(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", value);
  return text;
}

}  // namespace

void check_range(const std::string& flag, double value, double lo, double hi, RangeEnds ends,
                 const std::string& unit) {
  const bool above_lo = ends == RangeEnds::kOpenLow ? value > lo : value >= lo;
  const bool open_hi = ends == RangeEnds::kOpenHigh || std::isinf(hi);  // kNoMax: finite values only
  const bool below_hi = open_hi ? value < hi : value <= hi;
  if (above_lo && below_hi) return;  // false for NaN
  const std::string interval = std::string(ends == RangeEnds::kOpenLow ? "(" : "[") + number_text(lo) + ", " +
                               number_text(hi) + (open_hi ? ")" : "]");
  throw InputError(flag + " " + number_text(value) + " is out of range " + interval + (unit.empty() ? "" : " " + unit));
}

std::string Field::key() const {
  if (!json_key.empty()) return json_key;
  std::string out = flag.substr(flag.find_first_not_of('-'));
  for (char& c : out)
    if (c == '-') c = '_';
  return out;
}

}  // namespace chorus
