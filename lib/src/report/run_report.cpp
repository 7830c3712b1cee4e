#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/run_report.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "loopsmith/io/svg.hpp"

namespace loopsmith::report {

using io::LineStyle;
using io::PlotAxis;
using io::SvgPlot;
using io::palette;
using io::xml_escape;

std::string run_log_svg(const model::LogTable& log, const std::string& title) {
  const auto& t = log.get("t", "");
  const auto& r = log.get("r", "");
  const auto& y = log.get("y", "");
  const auto& u = log.get("u", "");
  std::vector<double> rd(r.size()), yd(y.size());
  std::transform(r.begin(), r.end(), rd.begin(), [](double v) { return v * kDegPerRad; });
  std::transform(y.begin(), y.end(), yd.begin(), [](double v) { return v * kDegPerRad; });
  auto range = [](const std::vector<double>& a, const std::vector<double>& b) {
    double lo = INFINITY, hi = -INFINITY;
    for (const auto* v : {&a, &b})
      for (const double x : *v) lo = std::min(lo, x), hi = std::max(hi, x);
    if (!(hi > lo)) lo -= 1.0, hi += 1.0;
    const double pad = 0.08 * (hi - lo);
    return std::pair{lo - pad, hi + pad};
  };
  const double t1 = t.empty() ? 1.0 : std::max(t.back(), 1e-9);
  const auto [plo, phi] = range(rd, yd);
  const auto [ulo, uhi] = range(u, u);
  SvgPlot pos({0.0, t1, false, "time (s)", {}}, {plo, phi, false, "position (deg)", {}}, title, 960, 400);
  pos.series(t, rd, {palette(1), 1.4, "5 3", 1.0}, "reference r");
  pos.series(t, yd, {palette(0), 1.6, "", 1.0}, "position y");
  SvgPlot cmd({0.0, t1, false, "time (s)", {}}, {ulo, uhi, false, "command (counts)", {}}, "", 960, 300);
  cmd.series(t, u, {palette(2), 1.2, "", 1.0}, "command u");
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"960\" height=\"700\" viewBox=\"0 0 960 700\">\n" + pos.str() +
         "<g transform=\"translate(0,400)\">\n" + cmd.str() + "</g>\n</svg>\n";
}

std::string run_stats_line(const RunSummary& s) {
  const auto& st = s.run.stats;
  std::string line = fmt::format(
      "{} periods in {:.3f} s ({:.3g} periods/s){}; overruns {}, faults {}, reloads {}, log dropped {}; "
      "jitter p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us",
      st.periods, st.wall_time_s, st.periods / std::max(st.wall_time_s, 1e-9), s.lockstep ? " lockstep" : "",
      st.overruns, st.faults, st.reloads, s.run.log_dropped, st.jitter_p50_us, st.jitter_p99_us, st.jitter_max_us);
  if (s.udp)
    line += fmt::format("; udp valid {}, malformed {}, duplicate {}, late {}, lost {}, restarts {}, stale {}, starved periods {}",
                        s.udp->valid, s.udp->malformed, s.udp->duplicate, s.udp->late, s.udp->lost, s.udp->restarts,
                        s.udp->stale, s.udp->starved_periods);
  return line;
}

std::string run_stats_json(const RunSummary& s) {
  const auto& st = s.run.stats;
  std::string udp = "null";
  if (s.udp)
    udp = fmt::format("{{\"valid\": {}, \"malformed\": {}, \"duplicate\": {}, \"late\": {}, \"lost\": {}, "
                      "\"restarts\": {}, \"stale\": {}, \"starved_periods\": {}, \"commands_sent\": {}}}",
                      s.udp->valid, s.udp->malformed, s.udp->duplicate, s.udp->late, s.udp->lost, s.udp->restarts,
                      s.udp->stale, s.udp->starved_periods, s.udp->commands_sent);
  return fmt::format("{{\"periods\": {}, \"duration_s\": {}, \"wall_time_s\": {}, \"lockstep\": {}, "
                     "\"overruns\": {}, \"faults\": {}, \"reloads\": {}, \"log_dropped\": {}, "
                     "\"jitter_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, "
                     "\"final_position_rad\": {}, \"stopped_by_signal\": {}, \"udp\": {}}}\n",
                     st.periods, detail::json_number(static_cast<double>(st.periods) * s.run.sample_time_s),
                     detail::json_number(st.wall_time_s), s.lockstep ? "true" : "false", st.overruns, st.faults, st.reloads,
                     s.run.log_dropped, detail::json_number(st.jitter_p50_us), detail::json_number(st.jitter_p99_us),
                     detail::json_number(st.jitter_max_us), detail::json_number(s.final_position_rad ? *s.final_position_rad : NAN),
                     s.stopped_by_signal ? "true" : "false", udp);
}

}  // namespace loopsmith::report
