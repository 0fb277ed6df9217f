#include "text.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

namespace chorus::monitor {
namespace {

bool numeric_array(const nlohmann::json& value) {
  return value.is_array() && std::all_of(value.begin(), value.end(), [](const auto& v) { return v.is_number() || v.is_null(); });
}

nlohmann::json array_summary(const nlohmann::json& value, std::size_t head) {
  double lo = std::numeric_limits<double>::infinity(), hi = -lo, sum = 0.0;
  std::size_t finite = 0;
  nlohmann::json first = nlohmann::json::array();
  for (const auto& v : value) {
    if (first.size() < head) first.push_back(v);
    if (!v.is_number()) continue;
    const double x = v.get<double>();
    lo = std::min(lo, x);
    hi = std::max(hi, x);
    sum += x;
    ++finite;
  }
  nlohmann::json out = {{"summary", std::to_string(value.size()) + " values"}, {"n", value.size()}, {"head", first}};
  if (finite) {
    out["min"] = lo;
    out["max"] = hi;
    out["mean"] = sum / static_cast<double>(finite);
  }
  return out;
}

std::string string_summary(const std::string& text, std::size_t max_chars) {
  const auto lines = static_cast<std::size_t>(std::count(text.begin(), text.end(), '\n')) + 1;
  const std::string first_line = text.substr(0, std::min(text.find('\n'), max_chars));
  return "<" + std::to_string(text.size()) + " chars, " + std::to_string(lines) + " lines> " + first_line + "...";
}

std::string scalar_text(const nlohmann::json& value) {
  if (value.is_null()) return "nan";
  if (value.is_string()) return value.get<std::string>();
  if (value.is_number_float()) return fmt(value.get<double>(), 6);
  return value.dump();
}

}  // namespace

nlohmann::json summarize(const nlohmann::json& value, const SummaryLimits& limits) {
  if (value.is_object()) {
    nlohmann::json out = nlohmann::json::object();
    for (auto it = value.begin(); it != value.end(); ++it) out[it.key()] = summarize(it.value(), limits);
    return out;
  }
  if (value.is_array()) {
    if (value.size() > limits.max_items && numeric_array(value)) return array_summary(value, 4);
    nlohmann::json out = nlohmann::json::array();
    for (const auto& v : value) out.push_back(summarize(v, limits));
    return out;
  }
  if (value.is_string()) {
    const auto& text = value.get_ref<const std::string&>();
    if (text.size() > limits.max_chars || text.find('\n') != std::string::npos) return string_summary(text, limits.max_chars);
  }
  return value;
}

std::string to_text(const nlohmann::json& value, const SummaryLimits& limits, int indent) {
  std::ostringstream out;
  const std::string pad(static_cast<std::size_t>(indent), ' ');
  for (auto it = value.begin(); it != value.end(); ++it) {
    const auto& v = it.value();
    out << pad << it.key() << ":";
    if (v.is_array() && v.size() > limits.max_items && numeric_array(v)) {
      const auto s = array_summary(v, 4);
      out << " [" << v.size() << " values";
      if (s.contains("min"))
        out << ": min " << fmt(s["min"].get<double>()) << " max " << fmt(s["max"].get<double>()) << " mean "
            << fmt(s["mean"].get<double>());
      out << "; first";
      for (const auto& h : s["head"]) out << " " << scalar_text(h);
      out << " ...]\n";
    } else if (v.is_array()) {
      out << " [";
      for (std::size_t i = 0; i < v.size(); ++i) out << (i ? ", " : "") << scalar_text(v[i]);
      out << "]\n";
    } else if (v.is_object()) {
      out << "\n" << to_text(v, limits, indent + 2);
    } else if (v.is_string()) {
      out << " " << summarize(v, limits).get<std::string>() << "\n";
    } else {
      out << " " << scalar_text(v) << "\n";
    }
  }
  return out.str();
}

std::string Table::render() const {
  std::vector<std::size_t> width(headers_.size(), 0);
  for (std::size_t c = 0; c < headers_.size(); ++c) width[c] = headers_[c].size();
  for (const auto& row : rows_)
    for (std::size_t c = 0; c < row.size() && c < width.size(); ++c) width[c] = std::max(width[c], row[c].size());
  auto is_number = [](const std::string& s) {
    const bool digit_first = !s.empty() && (std::isdigit(static_cast<unsigned char>(s[0])) ||
                                            ((s[0] == '-' || s[0] == '+') && s.size() > 1 &&
                                             std::isdigit(static_cast<unsigned char>(s[1]))));
    return digit_first && s.find(' ') == std::string::npos;
  };
  std::ostringstream out;
  auto line = [&](const std::vector<std::string>& row, bool header) {
    std::string text;
    for (std::size_t c = 0; c < width.size(); ++c) {
      const std::string cell = c < row.size() ? row[c] : "";
      const std::string fill(width[c] - std::min(width[c], cell.size()), ' ');
      if (c) text += "  ";
      text += (!header && c > 0 && is_number(cell)) ? fill + cell : cell + fill;
    }
    while (!text.empty() && text.back() == ' ') text.pop_back();
    out << text << "\n";
  };
  line(headers_, true);
  for (const auto& row : rows_) line(row, false);
  return out.str();
}

std::string fmt(double value, int digits) {
  if (!std::isfinite(value)) return "-";
  char buffer[64];
  if (std::fabs(value) >= 1e6 || (value != 0.0 && std::fabs(value) < 1e-3))
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  else if (std::fabs(value) >= std::pow(10.0, digits))
    std::snprintf(buffer, sizeof buffer, "%.0f", value);
  else
    std::snprintf(buffer, sizeof buffer, "%.*g", digits, value);
  return buffer;
}

std::string fmt_si(double value) {
  if (!std::isfinite(value)) return "-";
  const char* units[] = {"", "k", "M", "G", "T"};
  int u = 0;
  while (std::fabs(value) >= 1000.0 && u < 4) {
    value /= 1000.0;
    ++u;
  }
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, std::fabs(value) >= 100 ? "%.0f%s" : "%.3g%s", value, units[u]);
  return buffer;
}

std::string fmt_age(double seconds) {
  if (!std::isfinite(seconds) || seconds < 0) return "-";
  char buffer[32];
  if (seconds < 10) std::snprintf(buffer, sizeof buffer, "%.1fs", seconds);
  else if (seconds < 60) std::snprintf(buffer, sizeof buffer, "%.0fs", seconds);
  else std::snprintf(buffer, sizeof buffer, "%dm%02ds", static_cast<int>(seconds / 60), static_cast<int>(seconds) % 60);
  return buffer;
}

std::string fmt_json(const nlohmann::json& value, int digits) {
  if (value.is_number()) return fmt(value.get<double>(), digits);
  if (value.is_string()) return value.get<std::string>();
  if (value.is_boolean()) return value.get<bool>() ? "yes" : "no";
  return "-";
}

std::string hex_id(std::uint64_t id) {
  char buffer[20];
  std::snprintf(buffer, sizeof buffer, "%016llx", static_cast<unsigned long long>(id));
  return buffer;
}

}  // namespace chorus::monitor
