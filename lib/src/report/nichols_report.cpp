#include "report/intervals.hpp"
#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/nichols_report.hpp"

#include <algorithm>
#include <cmath>
#include <utility>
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

namespace {

std::string num_or(double v, const char* fmtspec, const char* none = "-") { return detail::cell(v, fmtspec, none); }

std::string fmt_or_inf(double v, const char* spec) { return num_or(v, spec, "-"); }

std::string csv_field(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) {
    if (c == '"') q += '"';
    q += c;
  }
  return q + "\"";
}

}  // namespace


namespace {

// The worst of each figure over a group's plants: the smallest margins, the largest Ms (an
// unstable loop is the worst of all, its margins -inf).
struct GroupWorst {
  double gm = INFINITY, pm = INFINITY, ms = -INFINITY;
  std::string gm_plant, pm_plant, ms_plant;
  bool all_stable = true;
};
GroupWorst worst_of(const analysis::NicholsResult& r, const model::ConditionGroup& g) {
  GroupWorst w;
  for (std::size_t i : g.plants) {
    const auto& l = r.loops[i];
    const auto& m = l.margins;
    const double gm = m.closed_loop_stable ? m.gain_margin_db : -INFINITY, pm = m.closed_loop_stable ? m.phase_margin_deg : -INFINITY;
    const double ms = m.closed_loop_stable ? m.ms_db : INFINITY;
    w.all_stable = w.all_stable && m.closed_loop_stable;
    if (w.gm_plant.empty() || gm < w.gm) w.gm = gm, w.gm_plant = l.name;
    if (w.pm_plant.empty() || pm < w.pm) w.pm = pm, w.pm_plant = l.name;
    if (w.ms_plant.empty() || ms > w.ms) w.ms = ms, w.ms_plant = l.name;
  }
  return w;
}

}  // namespace

std::string margins_table(const analysis::NicholsResult& r, const analysis::UncertaintyResult* u,
                          const std::vector<model::ConditionGroup>& groups) {
  std::size_t wname = 5;
  for (const auto& l : r.loops) wname = std::max(wname, l.name.size());
  wname = std::min<std::size_t>(wname, 40);
  std::string out = fmt::format("{:<{}}  {:>9}  {:>10}  {:>9}  {:>10}  {:>9}  {:>8}  {:>10}  {}\n", "plant", wname,
                                "GM_dB", "w_pc_rad/s", "PM_deg", "w_gc_rad/s", "DM_s", "Ms_dB", "w_ms_rad/s", "stable");
  for (const auto& l : r.loops) {
    const auto& m = l.margins;
    out += fmt::format("{:<{}}  {:>9}  {:>10}  {:>9}  {:>10}  {:>9}  {:>8}  {:>10}  {}\n", l.name, wname,
                       num_or(m.gain_margin_db, "{:.3f}"), num_or(m.w_phase_crossover_rad_s, "{:.5g}"),
                       num_or(m.phase_margin_deg, "{:.3f}"), num_or(m.w_gain_crossover_rad_s, "{:.5g}"),
                       num_or(m.delay_margin_s, "{:.4g}"), num_or(m.ms_db, "{:.3f}"), num_or(m.w_ms_rad_s, "{:.5g}"),
                       m.closed_loop_stable ? "yes" : "NO");
  }
  if (u) out += detail::margin_intervals_table(*u, wname);
  if (!groups.empty()) {
    out += "\nworst case per operating condition\n";
    out += fmt::format("{:<28}  {:>6}  {:>9}  {:<14}  {:>9}  {:<14}  {:>8}  {:<14}  {}\n", "condition", "plants", "GM_dB",
                       "(plant)", "PM_deg", "(plant)", "Ms_dB", "(plant)", "all stable");
    for (const auto& g : groups) {
      const GroupWorst w = worst_of(r, g);
      out += fmt::format("{:<28}  {:>6}  {:>9}  {:<14}  {:>9}  {:<14}  {:>8}  {:<14}  {}\n", g.condition + " = " + g.value,
                         g.plants.size(), num_or(w.gm, "{:.3f}"), w.gm_plant, num_or(w.pm, "{:.3f}"), w.pm_plant,
                         num_or(w.ms, "{:.3f}"), w.ms_plant, w.all_stable ? "yes" : "NO");
    }
  }
  return out;
}

namespace {
// JSON numbers: the shortest text that reads back as the same double; null if not finite.
}  // namespace

std::string margins_json(const analysis::NicholsResult& r, const analysis::UncertaintyResult* u,
                         const std::vector<model::ConditionGroup>& groups) {
  // Streamed rather than built as a DOM: a 100,000-plant set is 25 million tree nodes otherwise.
  // Strings still go through nlohmann::json for their escaping.
  std::string out;
  out.reserve(256 + 600 * r.loops.size());
  fmt::format_to(std::back_inserter(out), "{{\n  \"sample_rate_hz\": {},\n  \"compensator\": {},\n  \"plants\": [",
                 r.sample_rate_hz > 0 ? detail::json_number(r.sample_rate_hz) : "null", r.has_compensator ? detail::json_string(r.compensator_name) : "null");
  for (std::size_t i = 0; i < r.loops.size(); ++i) {
    const auto& l = r.loops[i];
    const auto& m = l.margins;
    fmt::format_to(std::back_inserter(out),
                   "{}\n    {{\n      \"name\": {},\n      \"gain_margin_db\": {},\n      \"w_phase_crossover_rad_s\": {},"
                   "\n      \"phase_margin_deg\": {},\n      \"w_gain_crossover_rad_s\": {},\n      \"delay_margin_s\": {},"
                   "\n      \"ms_db\": {},\n      \"w_ms_rad_s\": {},\n      \"closed_loop_stable\": {},"
                   "\n      \"crossings\": {{\n        \"gain\": [",
                   i ? "," : "", detail::json_string(l.name), detail::json_number(m.gain_margin_db), detail::json_number(m.w_phase_crossover_rad_s),
                   detail::json_number(m.phase_margin_deg), detail::json_number(m.w_gain_crossover_rad_s), detail::json_number(m.delay_margin_s), detail::json_number(m.ms_db),
                   detail::json_number(m.w_ms_rad_s), m.closed_loop_stable ? "true" : "false");
    for (std::size_t k = 0; k < m.gain_crossings.size(); ++k)
      fmt::format_to(std::back_inserter(out), "{}{{\"w_rad_s\": {}, \"phase_margin_deg\": {}}}", k ? ", " : "",
                     detail::json_number(m.gain_crossings[k].w_rad_s), detail::json_number(m.gain_crossings[k].phase_margin_deg));
    out += "],\n        \"phase\": [";
    for (std::size_t k = 0; k < m.phase_crossings.size(); ++k)
      fmt::format_to(std::back_inserter(out), "{}{{\"w_rad_s\": {}, \"gain_margin_db\": {}}}", k ? ", " : "",
                     detail::json_number(m.phase_crossings[k].w_rad_s), detail::json_number(m.phase_crossings[k].gain_margin_db));
    out += "]\n      }";
    if (u) {
      const auto& iv = u->loops[i];
      std::string events = "[";
      for (std::size_t k = 0; k < iv.events.size(); ++k) events += (k ? ", " : "") + detail::json_string(iv.events[k]);
      events += "]";
      const double n = static_cast<double>(std::max(iv.samples, 1L));
      if (iv.uncertain)
        fmt::format_to(std::back_inserter(out),
                       ",\n      \"intervals\": {{\"gain_margin_db\": {}, \"phase_margin_deg\": {}, \"delay_margin_s\": {}, "
                       "\"ms_db\": {}, \"unstable_fraction\": {}, \"crossings_changed_fraction\": {}, \"events\": {}}}",
                       detail::interval_json(iv.gm_db), detail::interval_json(iv.pm_deg), detail::interval_json(iv.dm_s), detail::interval_json(iv.ms_db),
                       detail::json_number(static_cast<double>(iv.unstable) / n), detail::json_number(static_cast<double>(iv.crossings_changed) / n),
                       events);
      else
        fmt::format_to(std::back_inserter(out), ",\n      \"intervals\": null, \"exact_because\": {}",
                       detail::json_string(iv.why_not.empty() ? "the plant set gives no uncertainty" : iv.why_not));
    }
    out += "\n    }";
  }
  out += r.loops.empty() ? "]" : "\n  ]";
  if (u) fmt::format_to(std::back_inserter(out), ",\n  \"confidence\": {},\n  \"samples\": {}", detail::json_number(u->confidence), u->samples);
  if (!groups.empty()) {
    out += ",\n  \"conditions\": [";
    for (std::size_t k = 0; k < groups.size(); ++k) {
      const auto& g = groups[k];
      const GroupWorst w = worst_of(r, g);
      std::string names = "[";
      for (std::size_t i = 0; i < g.plants.size(); ++i) names += (i ? ", " : "") + detail::json_string(r.loops[g.plants[i]].name);
      fmt::format_to(std::back_inserter(out),
                     "{}\n    {{\"condition\": {}, \"value\": {}, \"plants\": {}], \"gain_margin_db\": {{\"worst\": {}, \"plant\": {}}}, "
                     "\"phase_margin_deg\": {{\"worst\": {}, \"plant\": {}}}, \"ms_db\": {{\"worst\": {}, \"plant\": {}}}, \"all_stable\": {}}}",
                     k ? "," : "", detail::json_string(g.condition), detail::json_string(g.value), names, detail::json_number(w.gm),
                     detail::json_string(w.gm_plant), detail::json_number(w.pm), detail::json_string(w.pm_plant),
                     detail::json_number(w.ms), detail::json_string(w.ms_plant), w.all_stable ? "true" : "false");
    }
    out += "\n  ]";
  }
  out += "\n}\n";
  return out;
}

std::string nichols_csv(const analysis::NicholsResult& r) {
  std::string out = "plant,w_rad_s,gain_db,phase_deg\n";
  for (const auto& l : r.loops) {
    const std::string name = csv_field(l.name);
    for (const auto& p : l.curve) out += fmt::format("{},{:.8g},{:.8g},{:.8g}\n", name, p.w_rad_s, p.gain_db, p.phase_deg);
  }
  return out;
}

namespace {

constexpr double kGainLo = -50.0;
constexpr double kGainHi = 50.0;

// The phase window: what the curves span while their gain is in view, in 45 deg steps.
std::pair<double, double> phase_window(const analysis::NicholsResult& r) {
  double lo = -180.0, hi = -180.0;
  for (const auto& l : r.loops)
    for (const auto& p : l.curve)
      if (p.gain_db >= kGainLo && p.gain_db <= kGainHi && std::isfinite(p.phase_deg)) {
        lo = std::min(lo, p.phase_deg);
        hi = std::max(hi, p.phase_deg);
      }
  lo = std::max(std::floor(lo / 45.0) * 45.0, -540.0);
  hi = std::min(std::ceil(hi / 45.0) * 45.0, 180.0);
  if (hi - lo < 180.0) {
    lo = std::min(lo, -270.0);
    hi = std::max(hi, -90.0);
  }
  return {lo, hi};
}

// Closed-loop M-contours |L/(1+L)| = M: for L = r e^{j phi}, r^2 (1 - M^2) - 2 M^2 r cos(phi) - M^2 = 0;
// labelled, a closed contour (M > 1) at its top on the -180 deg line nearest the middle, an open one
// (M < 1) where it enters at the left edge.
void m_contours(SvgPlot& plot, double ph_lo, double ph_hi) {
  const LineStyle contour{"#9aa7b8", 0.8, "3 3", 1.0};
  for (double mdb : {12.0, 6.0, 3.0, 1.0, 0.5, 0.25, -1.0, -3.0, -6.0, -12.0, -20.0}) {
    const double M = std::pow(10.0, mdb / 20.0);
    const int n = 1441;
    std::vector<double> xs[2], ys[2];
    for (auto& v : xs) v.assign(n, NAN);
    for (auto& v : ys) v.assign(n, NAN);
    for (int i = 0; i < n; ++i) {
      const double phi = ph_lo + (ph_hi - ph_lo) * i / (n - 1);
      const double c = std::cos(phi * std::numbers::pi / 180.0);
      const double a = 1.0 - M * M;
      const double b = -2.0 * M * M * c;
      const double cc = -M * M;
      const double disc = b * b - 4 * a * cc;
      if (disc < 0.0) continue;
      const double sq = std::sqrt(disc);
      const double r1 = (-b + sq) / (2 * a);
      const double r2 = (-b - sq) / (2 * a);
      if (r1 > 0) {
        xs[0][i] = phi;
        ys[0][i] = 20 * std::log10(r1);
      }
      if (r2 > 0) {
        xs[1][i] = phi;
        ys[1][i] = 20 * std::log10(r2);
      }
    }
    for (int k = 0; k < 2; ++k) plot.polyline(xs[k], ys[k], contour);
    double lphi = -180.0 + 360.0 * std::round((0.5 * (ph_lo + ph_hi) + 180.0) / 360.0);
    if (M < 1.0) lphi = ph_lo + 2.0;
    const double c = std::cos(lphi * std::numbers::pi / 180.0);
    const double a = 1.0 - M * M;
    const double b = -2.0 * M * M * c;
    const double disc = b * b + 4 * a * M * M;
    if (disc >= 0.0) {
      const double rr = M > 1.0 ? (-b - std::sqrt(disc)) / (2 * a) : (-b + std::sqrt(disc)) / (2 * a);
      if (rr > 0 && std::isfinite(rr)) {
        const double g = 20 * std::log10(rr);
        if (g > kGainLo + 2 && g < kGainHi - 2)
          plot.label(lphi + 1.5, g + 0.8, fmt::format("{:g} dB", mdb), "start", "#7c8a9c", 9);
      }
    }
  }
}

// The 0 dB line, the -180 deg lines and the critical points, and the legend's notes on them.
void reference_lines(SvgPlot& plot, double ph_lo, double ph_hi) {
  const LineStyle ref{"#444", 1.0, "6 4", 1.0};
  plot.side_note("dashed grey: closed-loop |L/(1+L)|", "#7c8a9c");
  plot.side_note("contours in dB; x: critical point", "#7c8a9c");
  plot.side_note("bars: gain and phase margins", "#7c8a9c");
  plot.side_note("");
  plot.hline(0.0, ref);
  for (double c = -180.0 - 360.0 * 2; c <= ph_hi; c += 360.0) {
    if (c < ph_lo) continue;
    plot.vline(c, ref);
    plot.marker(c, 0.0, "#d62728", "", "cross");
  }
}

// A loop's margins: GM as a vertical bar at the phase crossover, PM as a horizontal bar at 0 dB,
// and both in the side panel.
void margin_marks(SvgPlot& plot, const analysis::LoopResult& l, const std::string& col) {
  const auto& m = l.margins;
  if (std::isfinite(m.gain_margin_db) && std::isfinite(m.w_phase_crossover_rad_s) && m.w_phase_crossover_rad_s > 0) {
    const auto pt = l.shape.at(m.w_phase_crossover_rad_s);
    const double gx[] = {pt.phase_deg, pt.phase_deg};
    const double gy[] = {0.0, -m.gain_margin_db};
    plot.polyline(gx, gy, LineStyle{col, 2.4, "", 0.7});
    plot.marker(pt.phase_deg, -m.gain_margin_db, col, "", "diamond");
  }
  if (std::isfinite(m.phase_margin_deg) && std::isfinite(m.w_gain_crossover_rad_s)) {
    const auto pt = l.shape.at(m.w_gain_crossover_rad_s);
    const double crit = pt.phase_deg - m.phase_margin_deg;
    const double px[] = {crit, pt.phase_deg};
    const double py[] = {0.0, 0.0};
    plot.polyline(px, py, LineStyle{col, 2.4, "", 0.7});
    plot.marker(pt.phase_deg, 0.0, col, "", "diamond");
  }
  plot.side_note(l.name.size() > 26 ? l.name.substr(0, 25) + "…" : l.name, col);
  plot.side_note(fmt::format("  GM {} dB @ {} rad/s", fmt_or_inf(m.gain_margin_db, "{:.1f}"),
                             fmt_or_inf(m.w_phase_crossover_rad_s, "{:.3g}")),
                 col);
  plot.side_note(fmt::format("  PM {}° @ {} rad/s", fmt_or_inf(m.phase_margin_deg, "{:.1f}"),
                             fmt_or_inf(m.w_gain_crossover_rad_s, "{:.3g}")),
                 col);
  if (!m.closed_loop_stable) plot.side_note("  closed loop UNSTABLE", "#d62728");
}

}  // namespace

std::string nichols_svg(const analysis::NicholsResult& r, const std::string& title) {
  const auto [ph_lo, ph_hi] = phase_window(r);
  PlotAxis x{ph_lo, ph_hi, false, "open-loop phase (deg)", {}};
  for (double v = ph_lo; v <= ph_hi + 1e-9; v += 45.0) x.ticks.push_back(v);
  PlotAxis y{kGainLo, kGainHi, false, "open-loop gain (dB)", {}};
  for (double v = kGainLo; v <= kGainHi + 1e-9; v += 10.0) y.ticks.push_back(v);
  std::string full_title = title;
  const std::size_t n_total = r.loops.size();
  const std::size_t n_shown = std::min<std::size_t>(n_total, 200);  // a chart of more is a blur
  if (n_shown < n_total) full_title += fmt::format(" ({} of {} loops shown)", n_shown, n_total);
  SvgPlot plot(x, y, full_title);
  m_contours(plot, ph_lo, ph_hi);
  reference_lines(plot, ph_lo, ph_hi);
  const std::size_t stride = n_total > n_shown ? n_total / n_shown : 1;
  std::size_t color = 0;
  for (std::size_t i = 0; i < n_total && color < n_shown; i += stride, ++color) {
    const auto& l = r.loops[i];
    std::vector<double> xs, ys;
    for (const auto& p : l.curve) {
      xs.push_back(p.phase_deg);
      ys.push_back(p.gain_db);
    }
    const std::string& col = palette(color);
    const LineStyle st{col, n_shown > 20 ? 0.8 : 1.8, "", n_shown > 20 ? 0.6 : 1.0};
    if (color < 12)
      plot.series(xs, ys, st, l.name);
    else
      plot.polyline(xs, ys, st);
    if (n_shown <= 12) margin_marks(plot, l, col);
  }
  return plot.str();
}

}  // namespace loopsmith::report
