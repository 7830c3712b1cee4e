#include "loopsmith/io/nonlinearity_spec.hpp"

#include <cmath>
#include <fmt/format.h>
#include <sstream>

#include "loopsmith/error.hpp"
#include "loopsmith/io/units.hpp"

namespace loopsmith::io {

using model::Nonlinearity;

std::unique_ptr<Nonlinearity> parse_nonlinearity(const std::string& spec, const std::string& what) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string args = colon == std::string::npos ? "" : spec.substr(colon + 1);
  // Every parameter is an angle (the elements map the actuator-side angle to the joint's), written
  // with its unit as every angle on the command line is (loopsmith(7), "Units"); the one
  // exception is stick-slip's ratio R, a plain number.
  auto numbers = [&](std::size_t want, std::size_t plain_from = 99) {
    std::vector<double> v;
    std::stringstream ss(args);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (v.size() >= plain_from) {
        try {
          std::size_t used = 0;
          v.push_back(std::stod(item, &used));
          if (used != item.size()) throw std::invalid_argument(item);
        } catch (...) {
          throw UsageError(fmt::format("{} {}: `{}` is not a number", what, spec, item));
        }
      } else {
        v.push_back(parse_angle(item, fmt::format("{} {}:", what, spec)));
      }
    }
    if (v.size() != want)
      throw UsageError(fmt::format("{} {}: {} takes {} parameter{}, got {}", what, spec, kind, want, want > 1 ? "s" : "",
                                   v.size()));
    for (double x : v)
      if (!(x > 0.0) || !std::isfinite(x)) throw UsageError(fmt::format("{} {}: parameters must be positive", what, spec));
    return v;
  };
  if (kind == "relay") return model::make_relay(numbers(1)[0]);
  if (kind == "hysteresis") {
    const auto v = numbers(2);
    return model::make_hysteresis_relay(v[0], v[1]);
  }
  if (kind == "deadzone") return model::make_deadzone(numbers(1)[0]);
  if (kind == "saturation") return model::make_saturation(numbers(1)[0]);
  if (kind == "backlash") return model::make_backlash(numbers(1)[0]);
  if (kind == "stick-slip") {
    const auto v = numbers(2, 1);
    if (v[1] < 1.0) throw UsageError(fmt::format("{} {}: the stiction ratio must be at least 1", what, spec));
    return model::make_stick_slip(v[0], v[1]);
  }
  if (kind == "table") {
    std::vector<std::pair<double, double>> pts;
    std::stringstream ss(args);
    std::string item;
    while (std::getline(ss, item, ',')) {
      const auto c = item.find(':');
      if (c == std::string::npos)
        throw UsageError(fmt::format("{} {}: `{}` is not x:y (two angles, e.g. 1mrad:0.5mrad)", what, spec, item));
      const std::string where = fmt::format("{} {}:", what, spec);
      pts.emplace_back(parse_angle(item.substr(0, c), where), parse_angle(item.substr(c + 1), where));
    }
    if (pts.empty()) throw UsageError(fmt::format("{} {}: a table needs points x:y", what, spec));
    for (std::size_t i = 0; i < pts.size(); ++i)
      if (!(pts[i].first > (i ? pts[i - 1].first : 0.0)) || !std::isfinite(pts[i].second))
        throw UsageError(fmt::format("{} {}: table x values must be positive and increasing", what, spec));
    return model::make_piecewise_linear(std::move(pts));
  }
  throw UsageError(fmt::format("{} {}: unknown element `{}` (relay, hysteresis, deadzone, saturation, backlash, "
                               "stick-slip, table)",
                               what, spec, kind));
}

}  // namespace loopsmith::io
