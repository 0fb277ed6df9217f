#pragma once
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace chorus::monitor {

/// How `summarize` shortens a sample.
struct SummaryLimits {
  std::size_t max_items = 8;    ///< longer arrays become a summary
  std::size_t max_chars = 120;  ///< longer strings, or any with a newline, become a summary
};

/// `value` with long arrays replaced by {"summary": "N values", "n", "min", "max", "mean",
/// "head"} and long strings by "<N chars, M lines> first line...".
nlohmann::json summarize(const nlohmann::json& value, const SummaryLimits& limits);

/// `value` (an object) as indented "key: value" lines, arrays summarized as in `summarize`.
std::string to_text(const nlohmann::json& value, const SummaryLimits& limits, int indent = 0);

/// A fixed-width table: columns sized to their widest cell; numbers right-aligned.
class Table {
 public:
  /// Starts a table with these column headers.
  explicit Table(std::vector<std::string> headers) : headers_(std::move(headers)) {}
  /// Appends a row (missing cells are blank).
  void add(std::vector<std::string> row) { rows_.push_back(std::move(row)); }
  /// True when no row was added.
  bool empty() const { return rows_.empty(); }
  /// The table as text, one line per row, with a header line.
  std::string render() const;

 private:
  std::vector<std::string> headers_;
  std::vector<std::vector<std::string>> rows_;
};

/// `value` with `digits` significant digits ("-" for NaN or null).
std::string fmt(double value, int digits = 3);
/// `value` in engineering style: 1.23k, 4.5M.
std::string fmt_si(double value);
/// Seconds as "0.8s", "12s", "3m05s".
std::string fmt_age(double seconds);
/// JSON number or null as text ("-" for null).
std::string fmt_json(const nlohmann::json& value, int digits = 3);
/// 64-bit ids as 16 hex digits.
std::string hex_id(std::uint64_t id);

}  // namespace chorus::monitor
