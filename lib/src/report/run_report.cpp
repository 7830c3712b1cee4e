#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/run_report.hpp"

#include "loopsmith/units.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <numbers>

#include "loopsmith/io/svg.hpp"

namespace loopsmith::report {

using io::LineStyle;
using io::PlotAxis;
using io::SvgPlot;
using io::palette;
using io::xml_escape;

std::string run_log_svg(const model::LogTable& log, const std::vector<std::string>& joints, const std::string& title) {
  const auto& t = log.get("t", "");
  struct Series {
    std::vector<double> r, y;
    const std::vector<double>* u;
  };
  std::vector<Series> js;
  for (const auto& name : joints) {
    const std::string sfx = joints.size() == 1 ? "" : "_" + name;
    const auto& r = log.get("r" + sfx, "");
    const auto& y = log.get("y" + sfx, "");
    Series s{std::vector<double>(r.size()), std::vector<double>(y.size()), &log.get("u" + sfx, "")};
    std::transform(r.begin(), r.end(), s.r.begin(), [](double v) { return v * kDegPerRad; });
    std::transform(y.begin(), y.end(), s.y.begin(), [](double v) { return v * kDegPerRad; });
    js.push_back(std::move(s));
  }
  double plo = INFINITY, phi = -INFINITY, ulo = INFINITY, uhi = -INFINITY;
  for (const auto& s : js) {
    for (const auto* v : {&s.r, &s.y})
      for (const double x : *v) plo = std::min(plo, x), phi = std::max(phi, x);
    for (const double x : *s.u) ulo = std::min(ulo, x), uhi = std::max(uhi, x);
  }
  auto pad = [](double& lo, double& hi) {
    if (!(hi > lo)) lo -= 1.0, hi += 1.0;
    const double p = 0.08 * (hi - lo);
    lo -= p, hi += p;
  };
  pad(plo, phi);
  pad(ulo, uhi);
  const double t1 = t.empty() ? 1.0 : std::max(t.back(), 1e-9);
  SvgPlot pos({0.0, t1, false, "time (s)", {}}, {plo, phi, false, "position (deg)", {}}, title, 960, 400);
  SvgPlot cmd({0.0, t1, false, "time (s)", {}}, {ulo, uhi, false, "command (counts)", {}}, "", 960, 300);
  for (std::size_t i = 0; i < js.size(); ++i) {
    const std::string who = joints.size() == 1 ? "" : " " + joints[i];
    const int c = static_cast<int>(i);
    pos.series(t, js[i].r, {palette(joints.size() == 1 ? 1 : c), 1.4, "5 3", 1.0}, "reference r" + who);
    pos.series(t, js[i].y, {palette(c), 1.6, "", 1.0}, "position y" + who);
    cmd.series(t, *js[i].u, {palette(joints.size() == 1 ? 2 : c), 1.2, "", 1.0}, "command u" + who);
  }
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
  if (st.arm_fault_period >= 0) line += fmt::format("; the arm went to its safe state in period {}", st.arm_fault_period);
  if (s.run.joints.size() > 1)
    for (std::size_t i = 0; i < s.run.joints.size(); ++i) {
      const auto& js = st.joint[i];
      line += fmt::format("; {}: faults {}, saturated {}, error rms {:.4g} deg, max {:.4g} deg", s.run.joints[i],
                          js.fault_periods, js.saturated_periods, js.rms_error_rad * kDegPerRad, js.max_error_rad * kDegPerRad);
      if (i < s.joints.size() && s.joints[i].true_tracking)
        line += fmt::format(" (true angle: rms {:.4g} deg)", s.joints[i].true_tracking->rms_rad * kDegPerRad);
    }
  if (s.udp)
    line += fmt::format("; udp valid {}, malformed {}, duplicate {}, late {}, lost {}, restarts {}, stale {}, starved periods {}",
                        s.udp->valid, s.udp->malformed, s.udp->duplicate, s.udp->late, s.udp->lost, s.udp->restarts,
                        s.udp->stale, s.udp->starved_periods);
  if (s.udp && s.udp->mismatched) line += fmt::format(", mismatched {}", s.udp->mismatched);
  return line;
}

std::string run_stats_json(const RunSummary& s) {
  const auto& st = s.run.stats;
  std::string udp = "null";
  if (s.udp)
    udp = fmt::format("{{\"valid\": {}, \"malformed\": {}, \"mismatched\": {}, \"duplicate\": {}, \"late\": {}, "
                      "\"lost\": {}, \"restarts\": {}, \"stale\": {}, \"starved_periods\": {}, \"commands_sent\": {}}}",
                      s.udp->valid, s.udp->malformed, s.udp->mismatched, s.udp->duplicate, s.udp->late, s.udp->lost,
                      s.udp->restarts, s.udp->stale, s.udp->starved_periods, s.udp->commands_sent);
  std::string joints = "[";
  for (std::size_t i = 0; i < s.run.joints.size(); ++i) {
    const auto& js = st.joint[i];
    const JointSummary none;
    const JointSummary& j = i < s.joints.size() ? s.joints[i] : none;
    const auto opt = [](const std::optional<double>& v) { return detail::json_number(v ? *v : NAN); };
    joints += fmt::format(
        "{}{{\"name\": {}, \"simulated_by\": {}, \"fault_periods\": {}, \"saturated_periods\": {}, \"rms_error_rad\": {}, "
        "\"max_error_rad\": {}, \"final_position_rad\": {}, \"true_rms_error_rad\": {}, \"true_max_error_rad\": {}}}",
        i ? ", " : "", nlohmann::json(s.run.joints[i]).dump(),
        j.simulated_by.empty() ? "null" : nlohmann::json(j.simulated_by).dump(), js.fault_periods, js.saturated_periods,
        detail::json_number(js.rms_error_rad), detail::json_number(js.max_error_rad), opt(j.final_position_rad),
        opt(j.true_tracking ? std::optional<double>(j.true_tracking->rms_rad) : std::nullopt),
        opt(j.true_tracking ? std::optional<double>(j.true_tracking->max_rad) : std::nullopt));
  }
  joints += "]";
  const std::optional<double> final_position =
      s.joints.size() == 1 ? s.joints.front().final_position_rad : std::optional<double>();
  return fmt::format("{{\"periods\": {}, \"duration_s\": {}, \"wall_time_s\": {}, \"lockstep\": {}, "
                     "\"overruns\": {}, \"faults\": {}, \"reloads\": {}, \"arm_fault_period\": {}, \"log_dropped\": {}, "
                     "\"jitter_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, "
                     "\"final_position_rad\": {}, \"stopped_by_signal\": {}, \"udp\": {}, \"joints\": {}}}\n",
                     st.periods, detail::json_number(static_cast<double>(st.periods) * s.run.sample_time_s),
                     detail::json_number(st.wall_time_s), s.lockstep ? "true" : "false", st.overruns, st.faults, st.reloads,
                     st.arm_fault_period >= 0 ? std::to_string(st.arm_fault_period) : "null", s.run.log_dropped, detail::json_number(st.jitter_p50_us), detail::json_number(st.jitter_p99_us),
                     detail::json_number(st.jitter_max_us), detail::json_number(final_position ? *final_position : NAN),
                     s.stopped_by_signal ? "true" : "false", udp, joints);
}

}  // namespace loopsmith::report
