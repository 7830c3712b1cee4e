#include "report/intervals.hpp"
#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/drive_report.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "loopsmith/io/svg.hpp"

namespace loopsmith::report {

using io::LineStyle;
using io::PlotAxis;
using io::SvgPlot;
using io::palette;
using io::xml_escape;

namespace {
std::string num_or(double v, const char* spec) { return detail::cell(v, spec); }
}  // namespace

std::string drive_chart_title(const analysis::DriveResult& r) {
  std::string title = fmt::format("Drive signal bound: |Gc/(1+Gc P)| x {:.3g} deg", r.options.theta_max_rad * 180.0 / std::numbers::pi);
  if (r.options.sample_rate_hz > 0) title += fmt::format(", {:g} Hz", r.options.sample_rate_hz);
  return title;
}

namespace {
// A group's largest drive peak (an unstable loop's is +inf) and whether all its plants pass.
struct DriveWorst {
  double peak = -INFINITY;
  std::string plant;
  bool all_pass = true;
};
DriveWorst worst_of(const analysis::DriveResult& r, const model::ConditionGroup& g) {
  DriveWorst w;
  for (std::size_t i : g.plants) {
    const auto& p = r.plants[i];
    const double v = p.closed_loop_stable ? p.peak_counts : INFINITY;
    w.all_pass = w.all_pass && p.pass;
    if (w.plant.empty() || v > w.peak) w.peak = v, w.plant = p.name;
  }
  return w;
}
}  // namespace

std::string drive_table(const analysis::DriveResult& r, const analysis::DriveUncertaintyResult* u,
                        const std::vector<model::ConditionGroup>& groups) {
  std::size_t wname = 5;
  for (const auto& p : r.plants) wname = std::max(wname, std::min<std::size_t>(p.name.size(), 40));
  std::string out = fmt::format("{:<{}}  {:>11}  {:>8}  {:>12}  {:>12}  {:>9}  {}\n", "plant", wname, "peak_counts",
                                "peak_dB", "w_peak_rad/s", "limit_counts", "margin_dB", "pass");
  for (const auto& p : r.plants)
    out += fmt::format("{:<{}}  {:>11}  {:>8}  {:>12}  {:>12}  {:>9}  {}\n", p.name, wname,
                       num_or(p.peak_counts, "{:.1f}"), num_or(p.peak_db, "{:.2f}"), num_or(p.w_peak_rad_s, "{:.5g}"),
                       fmt::format("{:g}", r.options.limit_counts), num_or(p.margin_db, "{:.2f}"),
                       !p.closed_loop_stable ? "NO (unstable)" : (p.pass ? "yes" : "NO"));
  if (u) out += detail::drive_intervals_table(*u, wname);
  if (!groups.empty()) {
    out += fmt::format("\nworst case per operating condition\n{:<28}  {:>6}  {:>11}  {:<14}  {}\n", "condition", "plants",
                       "peak_counts", "(plant)", "all pass");
    for (const auto& g : groups) {
      const DriveWorst w = worst_of(r, g);
      out += fmt::format("{:<28}  {:>6}  {:>11}  {:<14}  {}\n", g.condition + " = " + g.value, g.plants.size(),
                         num_or(w.peak, "{:.1f}"), w.plant, w.all_pass ? "yes" : "NO");
    }
  }
  return out;
}

std::string qft_table(const analysis::QftResult& q) {
  std::string out;
  if (q.cloud_confidence > 0.0) {
    const auto [lo, hi] = std::minmax_element(q.cloud_hull.begin(), q.cloud_hull.end());
    out += fmt::format("templates: the plants and each uncertain plant's {:g} % region ({} plants; checked on all, "
                       "templates and bounds on the hull: {} to {} a frequency)\n",
                       100.0 * q.cloud_confidence, q.cloud_region, q.cloud_hull.empty() ? 0 : *lo, q.cloud_hull.empty() ? 0 : *hi);
  }
  out += fmt::format("{:>10}  {:<17}  {:>9}  {:>9}  {:<12}  {}\n", "w_rad/s", "spec", "worst_dB", "bound_dB",
                                "worst_plant", "pass");
  for (const auto& c : q.checks)
    out += fmt::format("{:>10.4g}  {:<17}  {:>9.2f}  {:>9.2f}  {:<12}  {}\n", c.w_rad_s, analysis::to_string(c.spec),
                       detail::Shown{c.value_db}, detail::Shown{c.bound_db}, c.plant, c.pass ? "yes" : "NO");
  return out;
}

std::string drive_json(const analysis::DriveResult& r, const analysis::QftResult* q, const analysis::DriveUncertaintyResult* u,
                       const std::vector<model::ConditionGroup>& groups) {
  std::string out;
  out.reserve(256 + 300 * r.plants.size());
  auto o = std::back_inserter(out);
  fmt::format_to(o, "{{\n  \"theta_max_rad\": {},\n  \"limit_counts\": {},\n  \"sample_rate_hz\": {},\n  \"plants\": [",
                 detail::json_number(r.options.theta_max_rad), detail::json_number(r.options.limit_counts),
                 r.options.sample_rate_hz > 0 ? detail::json_number(r.options.sample_rate_hz) : "null");
  for (std::size_t i = 0; i < r.plants.size(); ++i) {
    const auto& p = r.plants[i];
    fmt::format_to(o,
                   "{}\n    {{\"name\": {}, \"peak_counts\": {}, \"peak_db\": {}, \"w_peak_rad_s\": {}, "
                   "\"limit_counts\": {}, \"margin_db\": {}, \"closed_loop_stable\": {}, \"pass\": {}}}",
                   i ? "," : "", detail::json_string(p.name), detail::json_number(p.peak_counts), detail::json_number(p.peak_db),
                   detail::json_number(p.w_peak_rad_s), detail::json_number(r.options.limit_counts), detail::json_number(p.margin_db),
                   p.closed_loop_stable ? "true" : "false", p.pass ? "true" : "false");
    if (u) {
      const auto& d = u->plants[i];
      out.pop_back();  // the object's closing brace: the interval goes inside
      std::string events = "[";
      for (std::size_t k = 0; k < d.events.size(); ++k) events += (k ? ", " : "") + detail::json_string(d.events[k]);
      if (d.uncertain)
        fmt::format_to(o, ", \"interval\": {}, \"unstable_fraction\": {}, \"events\": {}]}}", detail::interval_json(d.peak_counts),
                       detail::json_number(static_cast<double>(d.unstable) / static_cast<double>(std::max(d.samples, 1L))), events);
      else
        fmt::format_to(o, ", \"interval\": null, \"exact_because\": {}}}",
                       detail::json_string(d.why_not.empty() ? "the plant set gives no uncertainty" : d.why_not));
    }
  }
  out += r.plants.empty() ? "]" : "\n  ]";
  if (u) fmt::format_to(o, ",\n  \"confidence\": {},\n  \"samples\": {}", detail::json_number(u->confidence), u->samples);
  if (!groups.empty()) {
    out += ",\n  \"conditions\": [";
    for (std::size_t k = 0; k < groups.size(); ++k) {
      const auto& g = groups[k];
      const DriveWorst w = worst_of(r, g);
      std::string names = "[";
      for (std::size_t i = 0; i < g.plants.size(); ++i) names += (i ? ", " : "") + detail::json_string(r.plants[g.plants[i]].name);
      fmt::format_to(o, "{}\n    {{\"condition\": {}, \"value\": {}, \"plants\": {}], \"peak_counts\": {{\"worst\": {}, \"plant\": {}}}, \"all_pass\": {}}}",
                     k ? "," : "", detail::json_string(g.condition), detail::json_string(g.value), names,
                     detail::json_number(w.peak), detail::json_string(w.plant), w.all_pass ? "true" : "false");
    }
    out += "\n  ]";
  }
  if (q) {
    fmt::format_to(o, ",\n  \"qft\": {{\n    \"nominal\": {},", detail::json_string(q->nominal));
    if (q->cloud_confidence > 0.0)
      fmt::format_to(o, "\n    \"cloud\": {{\"confidence\": {}, \"region_plants\": {}, \"hull_plants\": [{}]}},",
                     detail::json_number(q->cloud_confidence), q->cloud_region, fmt::join(q->cloud_hull, ", "));
    out += "\n    \"checks\": [";
    for (std::size_t i = 0; i < q->checks.size(); ++i) {
      const auto& c = q->checks[i];
      fmt::format_to(o,
                     "{}\n      {{\"w_rad_s\": {}, \"spec\": \"{}\", \"worst_db\": {}, \"bound_db\": {}, "
                     "\"worst_plant\": {}, \"pass\": {}}}",
                     i ? "," : "", detail::json_number(c.w_rad_s), analysis::to_string(c.spec), detail::json_number(c.value_db), detail::json_number(c.bound_db),
                     detail::json_string(c.plant), c.pass ? "true" : "false");
    }
    out += q->checks.empty() ? "]\n  }" : "\n    ]\n  }";
  }
  out += "\n}\n";
  return out;
}

std::string drive_svg(const analysis::DriveResult& r, const std::string& title) {
  double lo = 1e300, hi = -1e300;
  for (const auto& p : r.plants)
    for (double v : p.counts_db)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  const double limit_db = 20.0 * std::log10(r.options.limit_counts);
  hi = std::max(hi, limit_db) + 10.0;
  lo = std::max(lo, hi - 120.0);
  lo = std::floor(lo / 10.0) * 10.0;
  hi = std::ceil(hi / 10.0) * 10.0;
  const auto& w = r.plants.empty() ? std::vector<double>{1.0, 10.0} : r.plants.front().w_rad_s;
  PlotAxis x{w.front(), w.back(), true, "frequency (rad/s)", {}};
  PlotAxis y{lo, hi, false, "|Gc/(1+Gc P)| theta_max (dB re 1 count)", {}};
  SvgPlot plot(x, y, title);
  plot.hline(limit_db, LineStyle{"#d62728", 1.6, "7 4", 1.0});
  plot.label(w.front() * 1.15, limit_db + 1.5, fmt::format("limit {:g} counts ({:.1f} dB)", r.options.limit_counts, limit_db),
             "start", "#d62728", 11);
  const std::size_t shown = std::min<std::size_t>(r.plants.size(), 200);
  const std::size_t stride = r.plants.size() > shown ? r.plants.size() / shown : 1;
  std::size_t color = 0;
  for (std::size_t i = 0; i < r.plants.size() && color < shown; i += stride, ++color) {
    const auto& p = r.plants[i];
    const LineStyle st{palette(color), shown > 20 ? 0.8 : 1.8, "", shown > 20 ? 0.6 : 1.0};
    if (color < 12)
      plot.series(p.w_rad_s, p.counts_db, st, p.name);
    else
      plot.polyline(p.w_rad_s, p.counts_db, st);
    if (color < 12) {
      plot.marker(p.w_peak_rad_s, p.peak_db, palette(color), "", "diamond");
      plot.side_note(fmt::format("{}: peak {:.0f} counts", p.name.size() > 14 ? p.name.substr(0, 13) + "…" : p.name,
                                 p.peak_counts),
                     palette(color));
      plot.side_note(fmt::format("  ({:.1f} dB) @ {:.3g} rad/s", p.peak_db, p.w_peak_rad_s), palette(color));
    }
  }
  return plot.str();
}

std::string qft_svg(const analysis::QftResult& q, const std::vector<std::pair<double, double>>& nominal_curve,
                    const std::string& title) {
  PlotAxis x{-360.0, 0.0, false, "open-loop phase (deg)", {}};
  for (double v = -360.0; v <= 0.0; v += 45.0) x.ticks.push_back(v);
  PlotAxis y{-40.0, 60.0, false, "open-loop gain (dB)", {}};
  SvgPlot plot(x, y, title);
  const LineStyle ref{"#444", 1.0, "6 4", 1.0};
  plot.hline(0.0, ref);
  plot.vline(-180.0, ref);
  plot.marker(-180.0, 0.0, "#d62728", "", "cross");
  // Bounds: the edges of the forbidden gains at each phase (the top edge of a bound forbids
  // what lies below it, as QFT charts draw them; a closed bound forbids its inside).
  for (std::size_t bi = 0; bi < q.bounds.size(); ++bi) {
    const auto& b = q.bounds[bi];
    std::size_t wi = 0;
    while (wi < q.options.w_design_rad_s.size() && q.options.w_design_rad_s[wi] != b.w_rad_s) ++wi;
    const std::string& col = palette(wi);
    std::vector<double> top_x, top_y, bot_x, bot_y;
    for (std::size_t k = 0; k < b.phase_deg.size(); ++k) {
      double tmax = NAN, bmin = NAN;
      for (const auto& [lo, hi] : b.forbidden_db[k]) {
        if (std::isfinite(hi) && hi < 60.0) tmax = std::isnan(tmax) ? hi : std::max(tmax, hi);
        if (std::isfinite(lo) && lo > -40.0) bmin = std::isnan(bmin) ? lo : std::min(bmin, lo);
      }
      top_x.push_back(b.phase_deg[k]);
      top_y.push_back(tmax);
      bot_x.push_back(b.phase_deg[k]);
      bot_y.push_back(bmin);
    }
    const std::string dash = b.spec == analysis::QftSpec::kRobustStability ? ""
                             : b.spec == analysis::QftSpec::kSensitivity ? "5 3"
                                                                          : "2 2";
    plot.polyline(top_x, top_y, LineStyle{col, 1.4, dash, 0.9});
    plot.polyline(bot_x, bot_y, LineStyle{col, 1.4, dash, 0.9});
  }
  // Nominal loop and the templates.
  std::vector<double> nx, ny;
  for (const auto& [ph, g] : nominal_curve) {
    nx.push_back(ph);
    ny.push_back(g);
  }
  plot.series(nx, ny, LineStyle{"#111", 2.0, "", 1.0}, "nominal " + q.nominal);
  for (std::size_t wi = 0; wi < q.templates.size(); ++wi) {
    const std::string& col = palette(wi);
    std::vector<double> tx, ty;
    // Draw the template as a polygon around its centroid.
    auto pts = q.templates[wi];
    double cx = 0, cy = 0;
    for (const auto& p : pts) {
      cx += p.phase_deg / static_cast<double>(pts.size());
      cy += p.gain_db / static_cast<double>(pts.size());
    }
    std::sort(pts.begin(), pts.end(), [&](const auto& a, const auto& b) {
      return std::atan2(a.gain_db - cy, (a.phase_deg - cx) / 4.0) < std::atan2(b.gain_db - cy, (b.phase_deg - cx) / 4.0);
    });
    for (const auto& p : pts) {
      tx.push_back(p.phase_deg);
      ty.push_back(p.gain_db);
      plot.marker(p.phase_deg, p.gain_db, col, "", "circle");
    }
    if (!tx.empty()) {
      tx.push_back(tx.front());
      ty.push_back(ty.front());
    }
    plot.series(tx, ty, LineStyle{col, 1.0, "", 0.8}, fmt::format("w = {:g} rad/s", q.options.w_design_rad_s[wi]));
    plot.marker(q.nominal_points[wi].first, q.nominal_points[wi].second, "#111", fmt::format("{:g}", q.options.w_design_rad_s[wi]),
                "diamond");
  }
  plot.side_note("bounds: solid robust stability,", "#555");
  plot.side_note("dashed sensitivity, dotted effort;", "#555");
  plot.side_note("at each w the nominal loop must", "#555");
  plot.side_note("be outside that w's closed bound", "#555");
  plot.side_note("and above its open ones (below", "#555");
  plot.side_note("the effort bound)", "#555");
  return plot.str();
}

}  // namespace loopsmith::report
