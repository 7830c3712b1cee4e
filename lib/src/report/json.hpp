// JSON numbers and strings for every report (private to lib/src/report): one rule, so that
// every tool prints the same number the same way.
#pragma once

#include <cmath>
#include <cstdlib>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace loopsmith::report::detail {

/// A number as JSON: the shortest text that reads back as v (after rounding to `digits`
/// significant digits when digits > 0: a standard deviation knows no more), -0 written as 0, and
/// null for NaN and the infinities (JSON has neither).
inline std::string json_number(double v, int digits = 0) {
  if (!std::isfinite(v)) return "null";
  if (digits > 0) v = std::strtod(fmt::format("{:.{}g}", v, digits).c_str(), nullptr);
  if (v == 0.0) v = 0.0;  // -0 -> 0
  return fmt::format("{}", v);
}

/// The same number for documents built as nlohmann trees.
inline nlohmann::ordered_json json_value(double v, int digits = 0) {
  const std::string s = json_number(v, digits);
  return s == "null" ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json::parse(s);
}

/// A string as JSON, quoted and escaped.
inline std::string json_string(std::string_view s) { return nlohmann::json(std::string(s)).dump(); }

}  // namespace loopsmith::report::detail
