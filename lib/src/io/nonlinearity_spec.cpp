#include "loopsmith/io/nonlinearity_spec.hpp"

#include <cmath>
#include <fmt/format.h>
#include <sstream>

#include "loopsmith/error.hpp"

namespace loopsmith::io {

using model::Nonlinearity;

std::unique_ptr<Nonlinearity> parse_nonlinearity(const std::string& spec, const std::string& what) {
  const auto colon = spec.find(':');
  const std::string kind = spec.substr(0, colon);
  const std::string args = colon == std::string::npos ? "" : spec.substr(colon + 1);
  auto numbers = [&](std::size_t want) {
    std::vector<double> v;
    std::stringstream ss(args);
    std::string item;
    while (std::getline(ss, item, ',')) {
      try {
        std::size_t used = 0;
        v.push_back(std::stod(item, &used));
        if (used != item.size()) throw std::invalid_argument(item);
      } catch (...) {
        throw UsageError(fmt::format("{} {}: `{}` is not a number", what, spec, item));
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
    const auto v = numbers(2);
    if (v[1] < 1.0) throw UsageError(fmt::format("{} {}: the stiction ratio must be at least 1", what, spec));
    return model::make_stick_slip(v[0], v[1]);
  }
  if (kind == "table") {
    std::vector<std::pair<double, double>> pts;
    std::stringstream ss(args);
    std::string item;
    while (std::getline(ss, item, ',')) {
      const auto c = item.find(':');
      try {
        if (c == std::string::npos) throw std::invalid_argument(item);
        pts.emplace_back(std::stod(item.substr(0, c)), std::stod(item.substr(c + 1)));
      } catch (...) {
        throw UsageError(fmt::format("{} {}: `{}` is not x:y", what, spec, item));
      }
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
