// A figure with its interval (analysis/uncertainty.hpp) as every report shows it (private to
// lib/src/report): in a table "25.46 [25.10, 25.81 | 25.09, 25.82]" (the nominal, the first-order
// interval, the cloud's), in JSON {"stddev", "first_order", "monte_carlo", "compared", "agree"}.
#pragma once

#include <cmath>
#include <fmt/format.h>
#include <string>

#include "loopsmith/analysis/uncertainty.hpp"
#include "report/json.hpp"
#include "report/shown.hpp"

namespace loopsmith::report::detail {

inline std::string interval_cell(const analysis::FigureInterval& f, const char* fmt_one) {
  auto v = [&](double x) { return cell(x, fmt_one, "-"); };
  if (!std::isfinite(f.value)) return v(f.value);
  std::string s = v(f.value) + " [";
  if (f.stddev > 0.0) s += v(f.first_lo) + ", " + v(f.first_hi) + " | ";
  s += v(f.mc_lo) + ", " + v(f.mc_hi) + "]";
  if (f.compared && !f.agree) s += " (!)";
  return s;
}

inline std::string interval_json(const analysis::FigureInterval& f) {
  return fmt::format("{{\"stddev\": {}, \"first_order\": [{}, {}], \"monte_carlo\": [{}, {}], \"compared\": {}, \"agree\": {}}}",
                     json_number(f.stddev, 6), json_number(f.first_lo), json_number(f.first_hi), json_number(f.mc_lo),
                     json_number(f.mc_hi), f.compared ? "true" : "false", f.agree ? "true" : "false");
}

/// The margins' intervals of each loop ("intervals, 95 %: ...", with the events and disagreements
/// as notes), plant names padded to wname.
std::string margin_intervals_table(const analysis::UncertaintyResult& u, std::size_t wname);
/// The drive peaks' intervals, the same way.
std::string drive_intervals_table(const analysis::DriveUncertaintyResult& u, std::size_t wname);

}  // namespace loopsmith::report::detail
