#include "loopsmith/io/units.hpp"

#include <cmath>
#include <fast_float/fast_float.h>
#include <fmt/format.h>
#include <numbers>
#include <utility>
#include <vector>

#include "loopsmith/error.hpp"

namespace loopsmith::io {

namespace {

double parse_with_units(std::string_view text, const std::string& what,
                        const std::vector<std::pair<std::string_view, double>>& units, const char* choices) {
  while (!text.empty() && text.front() == ' ') text.remove_prefix(1);
  while (!text.empty() && text.back() == ' ') text.remove_suffix(1);
  double v = 0.0;
  const auto r = fast_float::from_chars(text.data(), text.data() + text.size(), v);
  if (r.ec != std::errc() || r.ptr == text.data())
    throw UsageError(fmt::format("{} {:?}: not a number with a unit ({})", what, std::string(text), choices));
  std::string_view unit(r.ptr, static_cast<std::size_t>(text.data() + text.size() - r.ptr));
  while (!unit.empty() && unit.front() == ' ') unit.remove_prefix(1);
  if (unit.empty())
    throw UsageError(fmt::format("{} {}: give the unit ({}), e.g. {}{}", what, std::string(text), choices,
                                 std::string(text), units.front().first));
  for (const auto& [name, factor] : units)
    if (unit == name) {
      if (!std::isfinite(v)) throw UsageError(fmt::format("{} {}: not finite", what, std::string(text)));
      return v * factor;
    }
  throw UsageError(fmt::format("{} {}: unknown unit `{}` ({})", what, std::string(text), std::string(unit), choices));
}

}  // namespace

double parse_angle(std::string_view text, const std::string& what) {
  static const std::vector<std::pair<std::string_view, double>> units = {
      {"deg", std::numbers::pi / 180.0}, {"rad", 1.0}, {"mrad", 1e-3}};
  return parse_with_units(text, what, units, "deg, rad or mrad");
}

double parse_duration(std::string_view text, const std::string& what) {
  static const std::vector<std::pair<std::string_view, double>> units = {
      {"s", 1.0}, {"ms", 1e-3}, {"min", 60.0}};
  return parse_with_units(text, what, units, "s, ms or min");
}

}  // namespace loopsmith::io
