#include "loopsmith/io/units.hpp"

#include <cmath>
#include <fast_float/fast_float.h>
#include <fmt/format.h>
#include <numbers>
#include <span>
#include <utility>

#include "loopsmith/error.hpp"

namespace loopsmith::io {

namespace {

struct Unit {
  std::string_view name;
  double factor;  ///< value in the quantity's base unit = number * factor
};

constexpr double kPi = std::numbers::pi;

// The first unit of each list is the base unit; the first two are the ones a refused bare
// number is shown in.
constexpr Unit kAngleUnits[] = {{"rad", 1.0}, {"deg", kPi / 180.0}, {"mrad", 1e-3}};
constexpr Unit kDurationUnits[] = {{"s", 1.0}, {"ms", 1e-3}, {"min", 60.0}};
constexpr Unit kFrequencyUnits[] = {{"Hz", 1.0}, {"rad/s", 0.5 / kPi}, {"kHz", 1e3}};
constexpr Unit kAngularFrequencyUnits[] = {{"rad/s", 1.0}, {"Hz", 2.0 * kPi}, {"kHz", 2e3 * kPi}};
constexpr Unit kAngularRateUnits[] = {{"rad/s", 1.0}, {"deg/s", kPi / 180.0}, {"mrad/s", 1e-3}};

std::span<const Unit> units_of(Quantity q) {
  switch (q) {
    case Quantity::kAngle: return kAngleUnits;
    case Quantity::kDuration: return kDurationUnits;
    case Quantity::kFrequency: return kFrequencyUnits;
    case Quantity::kAngularFrequency: return kAngularFrequencyUnits;
    case Quantity::kAngularRate: return kAngularRateUnits;
  }
  return kAngleUnits;
}

const char* quantity_name(Quantity q) {
  switch (q) {
    case Quantity::kAngle: return "an angle";
    case Quantity::kDuration: return "a duration";
    case Quantity::kFrequency:
    case Quantity::kAngularFrequency: return "a frequency";
    case Quantity::kAngularRate: return "an angular rate";
  }
  return "a quantity";
}

std::string choices(std::span<const Unit> units) {
  std::string s;
  for (std::size_t i = 0; i < units.size(); ++i)
    s += fmt::format("{}{}", i == 0 ? "" : i + 1 == units.size() ? " or " : ", ", units[i].name);
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

}  // namespace

std::string_view base_unit(Quantity q) { return units_of(q).front().name; }

double parse_quantity(std::string_view raw, Quantity q, const std::string& what) {
  const std::span<const Unit> units = units_of(q);
  const std::string_view text = trim(raw);
  const std::string shown(text);
  double v = 0.0;
  const auto r = fast_float::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || r.ptr == text.data())
    throw UsageError(fmt::format("{} {:?}: not {} (a number and its unit: {})", what, shown, quantity_name(q),
                                 choices(units)));
  const std::string_view unit = trim(std::string_view(r.ptr, static_cast<std::size_t>(text.data() + text.size() - r.ptr)));
  if (r.ec != std::errc() || !std::isfinite(v))
    throw UsageError(fmt::format("{} {}: not a finite number", what, shown));
  if (unit.empty()) {
    // Both readings of the bare number, so that the example shown is right whichever was meant.
    const Unit& a = units[0];
    const Unit& b = units[1];
    throw UsageError(fmt::format("{} {}: a bare number is refused, its unit decides how it reads ({}): "
                                 "write {}{} (= {:.3g}{}) or {}{} (= {:.3g}{})",
                                 what, shown, choices(units), shown, a.name, v * a.factor / b.factor, b.name, shown,
                                 b.name, v * b.factor / a.factor, a.name));
  }
  for (const Unit& u : units)
    if (unit == u.name) {
      const double value = v * u.factor;
      if (!std::isfinite(value)) throw UsageError(fmt::format("{} {}: not a finite number", what, shown));
      return value;
    }
  throw UsageError(fmt::format("{} {}: `{}` is not a unit of {} (use {})", what, shown, std::string(unit),
                               quantity_name(q), choices(units)));
}

}  // namespace loopsmith::io
