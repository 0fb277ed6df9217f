#include "chorus/config_fields.hpp"

#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace chorus {
namespace {

std::string number_text(double value) {
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", value);
  return text;
}

[[noreturn]] void refuse_text(const Field& field, const std::string& text, const std::string& expected) {
  throw InputError(field.flag + " '" + text + "' is not " + expected);
}

/// The number all of `text` spells (strtod's syntax), or refuse_text.
double spelled_number(const Field& field, const std::string& text, const std::string& expected) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    refuse_text(field, text, expected);
  }
  if (used != text.size()) refuse_text(field, text, expected);
  return value;
}

/// An unsigned integer of at most `max` spelled by all of `text`, or refuse_text.
std::uint64_t unsigned_text(const Field& field, const std::string& text, std::uint64_t max) {
  const std::string expected = "a whole number in [0, " + std::to_string(max) + "]";
  if (text.empty() || text.find_first_not_of("0123456789") != std::string::npos) refuse_text(field, text, expected);
  try {
    const unsigned long long value = std::stoull(text);
    if (value <= max) return value;
  } catch (const std::exception&) {
  }
  refuse_text(field, text, expected);
}

}  // namespace

std::vector<std::string> split_commas(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string join_commas(const std::vector<std::string>& items) {
  std::string out;
  for (const std::string& item : items) out += (out.empty() ? "" : ",") + item;
  return out;
}

void parse_field_text(const Field&, const std::string& text, std::string& value) { value = text; }

void parse_field_text(const Field&, const std::string& text, std::vector<std::string>& value) {
  value = split_commas(text);
}

void parse_field_text(const Field& field, const std::string& text, bool& value) {
  if (text != "true" && text != "false") refuse_text(field, text, "true or false");
  value = text == "true";
}

void parse_field_text(const Field& field, const std::string& text, double& value) {
  value = spelled_number(field, text, "a number");
}

void parse_field_text(const Field& field, const std::string& text, std::uint64_t& value) {
  value = unsigned_text(field, text, std::numeric_limits<std::uint64_t>::max());
}

void parse_field_text(const Field& field, const std::string& text, unsigned& value) {
  value = static_cast<unsigned>(unsigned_text(field, text, std::numeric_limits<unsigned>::max()));
}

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
