#include "report/intervals.hpp"
#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/limit_cycle_report.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <numbers>

#include "loopsmith/io/svg.hpp"

namespace loopsmith::report {

using analysis::LimitCycleCase;
using analysis::NicholsCurve;

using io::LineStyle;
using io::PlotAxis;
using io::SvgPlot;
using io::palette;
using io::xml_escape;

namespace {
constexpr double kCount = 2.0 * std::numbers::pi / 4096.0;  // one resolver count [rad]

// The exact orbit's loop with the rig's noise (null without noise).
std::string under_noise_json(const std::optional<analysis::OrbitUnderNoise>& u, bool joint) {
  if (!u) return "null";
  return fmt::format("{{\"noise_rad\": {}, \"seed\": {}, \"keeps\": {}, \"amplitude_rad\": {}, \"joint_amplitude_rad\": {}, "
                     "\"w_rad_s\": {}, \"band_rad\": {}, \"note\": {}}}",
                     detail::json_number(u->noise_rad), u->seed, u->keeps ? "true" : "false",
                     u->w_rad_s > 0.0 ? detail::json_number(u->amplitude_rad) : "null",
                     joint && u->w_rad_s > 0.0 ? detail::json_number(u->joint_amplitude_rad) : "null",
                     u->w_rad_s > 0.0 ? detail::json_number(u->w_rad_s) : "null",
                     u->w_rad_s > 0.0 ? fmt::format("[{}, {}]", detail::json_number(u->band_low_rad), detail::json_number(u->band_high_rad))
                                      : "null",
                     detail::json_string(u->note));
}

// An exact orbit (exact: with its "under_noise") or a simulated cycle.
std::string cycle_json(const analysis::ExactCycle& e, bool joint, bool exact) {
  // Where the loop settles (an orbit's neighbourhood, or the attractor when no orbit closes).
  const std::string band = e.band_high_rad > 0.0
                               ? fmt::format("[{}, {}]", detail::json_number(e.band_low_rad), detail::json_number(e.band_high_rad))
                               : "null";
  if (!e.found)
    return fmt::format("{{\"found\": false, \"band_rad\": {}, \"quasi_periodic\": {}, \"note\": {}{}}}", band,
                       e.quasi_periodic ? "true" : "false", detail::json_string(e.note), exact ? ", \"under_noise\": null" : "");
  return fmt::format(
      "{{\"found\": true, \"amplitude_rad\": {}, \"joint_amplitude_rad\": {}, \"w_rad_s\": {}, \"period_s\": {}, "
      "\"stable\": {}, \"max_floquet_multiplier\": {}, \"period_samples\": {}, \"band_rad\": {}, \"quasi_periodic\": {}, "
      "\"note\": {}{}}}",
      detail::json_number(e.amplitude_rad), joint ? detail::json_number(e.joint_amplitude_rad) : "null", detail::json_number(e.w_rad_s), detail::json_number(2 * std::numbers::pi / e.w_rad_s),
      e.stable ? "true" : "false", detail::json_number(e.max_multiplier), e.period_samples, band,
      e.quasi_periodic ? "true" : "false", detail::json_string(e.note),
      exact ? ", \"under_noise\": " + under_noise_json(e.under_noise, joint) : "");
}

// The exact orbit's verdict: kept (its multipliers inside the unit circle), kept as a band around
// an orbit unstable on its pattern of sample events, or left; a quantized loop's orbit has no
// multipliers (NaN): kept or left.
std::string exact_verdict(const analysis::ExactCycle& e) {
  if (std::isnan(e.max_multiplier)) return e.stable ? "yes" : "no";
  if (!e.stable) return fmt::format("no (|m|={:.3g})", e.max_multiplier);
  return e.max_multiplier < 1.0 ? "yes" : "yes (band)";
}
}  // namespace

std::string limit_cycle_table(const std::vector<LimitCycleCase>& cases, bool exact, bool simulated,
                              const analysis::CycleUncertaintyResult* u) {
  std::size_t wn = 5;
  for (const auto& c : cases) wn = std::max(wn, std::min<std::size_t>(c.plant.size(), 30));
  std::string out = fmt::format("{:<{}}  {:>6}  {:>9}  {:>10}  {:>8}  {:>9}  {:>8}  {:>9}  {:<8}", "plant", wn, "ratio",
                                "A_mrad", "joint_mrad", "joint_ct", "w_rad/s", "f_Hz", "period_s", "stable");
  if (exact) out += fmt::format("  {:>11}  {:>11}  {:<12}", "exact_A_mrad", "exact_w", "exact_stable");
  // With noise, whether the noisy loop keeps each orbit (the exact verdict is the noiseless loop's).
  bool noisy = false;
  for (const auto& c : cases)
    for (const auto& y : c.result.cycles) noisy = noisy || (exact && y.exact && y.exact->under_noise);
  if (noisy) out += fmt::format("  {:<11}", "noisy_keeps");
  if (simulated) out += fmt::format("  {:>9}  {:>9}", "sim_A_mrad", "sim_w");
  std::string row_notes;  // what the exact and simulated cycles say of themselves (a band, a quantizer that dominates)
  out += "\n";
  for (const auto& c : cases) {
    const std::string ratio = c.ratio > 0 ? fmt::format("{:g}", c.ratio) : "-";
    if (!c.linear_stable)
      out += fmt::format("{:<{}}  {:>6}  the linear loop is unstable (the element as a unit gain): no cycle analysis holds\n",
                         c.plant, wn, ratio);
    if (c.result.cycles.empty()) {
      out += fmt::format("{:<{}}  {:>6}  no limit cycle: the curves come within {:.2f} dB (at {:.4g} rad/s, A = {:.4g} mrad)\n",
                         c.plant, wn, ratio, detail::Shown{c.result.closest_approach_db}, c.result.closest_w_rad_s,
                         c.result.closest_amplitude_rad * 1e3);
      continue;
    }
    for (const auto& y : c.result.cycles) {
      // A relay's or a saturation's output is a level, not the joint's position: no joint columns.
      const std::string joint_mrad = c.joint_output ? fmt::format("{:.4f}", y.joint_amplitude_rad * 1e3) : "-";
      const std::string joint_ct = c.joint_output ? fmt::format("{:.2f}", y.joint_amplitude_rad / kCount) : "-";
      out += fmt::format("{:<{}}  {:>6}  {:>9.4f}  {:>10}  {:>8}  {:>9.4f}  {:>8.4f}  {:>9.3f}  {:<8}", c.plant, wn, ratio,
                         y.amplitude_rad * 1e3, joint_mrad, joint_ct, y.w_rad_s,
                         y.w_rad_s / (2 * std::numbers::pi), 2 * std::numbers::pi / y.w_rad_s, y.stable ? "yes" : "no");
      if (exact) {
        if (y.exact && y.exact->found)
          out += fmt::format("  {:>11.4f}  {:>11.4f}  {:<12}", y.exact->amplitude_rad * 1e3, y.exact->w_rad_s,
                             exact_verdict(*y.exact));
        else
          out += fmt::format("  {:>11}  {:>11}  {:<12}", "-", "-", "not found");
        if (noisy)
          out += fmt::format("  {:<11}", !y.exact || !y.exact->under_noise ? "-" : y.exact->under_noise->keeps ? "yes" : "no");
        if (y.exact && !y.exact->note.empty())
          row_notes += fmt::format("note: {}{}: exact: {}\n", c.plant, c.ratio > 0 ? fmt::format(", ratio {:g}", c.ratio) : "",
                                   y.exact->note);
        if (y.exact && y.exact->under_noise)
          row_notes += fmt::format("note: {}{}: exact: {}\n", c.plant, c.ratio > 0 ? fmt::format(", ratio {:g}", c.ratio) : "",
                                   y.exact->under_noise->note);
      }
      if (simulated) {
        if (y.simulated && y.simulated->found)
          out += fmt::format("  {:>9.4f}  {:>9.4f}", y.simulated->amplitude_rad * 1e3, y.simulated->w_rad_s);
        else
          out += fmt::format("  {:>9}  {:>9}", "rest", "-");
        if (y.simulated && y.simulated->found && !y.simulated->note.empty())
          row_notes += fmt::format("note: {}{}: simulated: {}\n", c.plant, c.ratio > 0 ? fmt::format(", ratio {:g}", c.ratio) : "",
                                   y.simulated->note);
      }
      out += "\n";
    }
  }
  out += row_notes;
  if (u) {
    out += fmt::format("\ncycle amplitude at the element input, {:g} %: value [first order lo, hi | Monte Carlo lo, hi] rad, "
                       "{} samples a plant\n",
                       100.0 * u->confidence, u->samples);
    std::string notes;
    for (const auto& cu : u->cycles) {
      const auto& c = cases[cu.case_index];
      const std::string who = c.ratio > 0 ? fmt::format("{}, ratio {:g}", c.plant, c.ratio) : fmt::format("{}, {}", c.plant, c.element);
      if (!cu.uncertain) {
        out += fmt::format("{:<32}  exact: {}\n", who, cu.why_not.empty() ? "the plant set gives no uncertainty" : cu.why_not);
        continue;
      }
      out += fmt::format("{:<32}  {}\n", who, detail::interval_cell(cu.amplitude_rad, "{:.6g}"));
      for (const auto& e : cu.events) notes += fmt::format("  {}: {}: not a smooth interval\n", who, e);
      if (cu.amplitude_rad.compared && !cu.amplitude_rad.agree)
        notes += fmt::format("  {}: (!) first order and Monte Carlo disagree by more than 10 % of the width\n", who);
    }
    out += notes;
  }
  return out;
}

std::string limit_cycle_json(const std::vector<LimitCycleCase>& cases, double fs, const analysis::CycleUncertaintyResult* u,
                             const std::string& against) {
  std::string out = fmt::format("{{\n  \"sample_rate_hz\": {},\n  \"cases\": [", fs > 0 ? detail::json_number(fs) : "null");
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const auto& c = cases[i];
    out += fmt::format("{}\n    {{\"plant\": {}, \"ratio\": {}, \"nonlinearity\": {}, \"linear_loop_stable\": {}, \"limit_cycles\": [",
                       i ? "," : "", detail::json_string(c.plant), c.ratio > 0 ? detail::json_number(c.ratio) : "null",
                       detail::json_string(c.element), c.linear_stable ? "true" : "false");
    for (std::size_t k = 0; k < c.result.cycles.size(); ++k) {
      const auto& y = c.result.cycles[k];
      out += fmt::format(
          "{}\n      {{\"amplitude_rad\": {}, \"joint_amplitude_rad\": {}, \"joint_amplitude_counts\": {}, \"w_rad_s\": {}, "
          "\"frequency_hz\": {}, \"period_s\": {}, \"stable\": {}, \"residual\": {}, \"exact\": {}, \"simulated\": {}}}",
          k ? "," : "", detail::json_number(y.amplitude_rad), c.joint_output ? detail::json_number(y.joint_amplitude_rad) : "null",
          c.joint_output ? detail::json_number(y.joint_amplitude_rad / kCount) : "null",
          detail::json_number(y.w_rad_s), detail::json_number(y.w_rad_s / (2 * std::numbers::pi)), detail::json_number(2 * std::numbers::pi / y.w_rad_s),
          y.stable ? "true" : "false", detail::json_number(y.residual), y.exact ? cycle_json(*y.exact, c.joint_output, true) : "null",
          y.simulated ? cycle_json(*y.simulated, c.joint_output, false) : "null");
    if (u)
      for (const auto& cu : u->cycles) {
        if (cu.case_index != i || cu.cycle_index != k) continue;
        out.pop_back();  // the cycle's closing brace: the interval goes inside
        std::string events = "[";
        for (std::size_t q = 0; q < cu.events.size(); ++q) events += (q ? ", " : "") + detail::json_string(cu.events[q]);
        if (cu.uncertain)
          out += fmt::format(", \"interval\": {}, \"lost_fraction\": {}, \"events\": {}]}}", detail::interval_json(cu.amplitude_rad),
                             detail::json_number(static_cast<double>(cu.lost) / static_cast<double>(std::max(cu.samples, 1L))), events);
        else
          out += fmt::format(", \"interval\": null, \"exact_because\": {}}}",
                             detail::json_string(cu.why_not.empty() ? "the plant set gives no uncertainty" : cu.why_not));
      }
    }
    out += c.result.cycles.empty() ? "]" : "\n    ]";
    if (c.result.cycles.empty())
      out += fmt::format(", \"closest_approach_db\": {}, \"closest_w_rad_s\": {}", detail::json_number(c.result.closest_approach_db),
                         detail::json_number(c.result.closest_w_rad_s));
    out += "}";
  }
  out += cases.empty() ? "]" : "\n  ]";
  if (u) out += fmt::format(",\n  \"confidence\": {},\n  \"samples\": {}", detail::json_number(u->confidence), u->samples);
  if (!against.empty()) out += ",\n  \"against\": " + against;
  out += "\n}\n";
  return out;
}

std::string hunting_check_text(const std::string& plant, const std::string& log, const analysis::HuntingCheck& h) {
  std::string out = fmt::format("\nagainst the hunting log {} ({}):\n", log, plant);
  out += fmt::format("  log:        joint {:.4g} mrad at {:.4g} rad/s ({} periods, amplitudes within {:.0f} %){}\n",
                     h.measured.joint_amplitude_rad * 1e3, h.measured.w_rad_s, h.measured.periods, 100.0 * h.measured.amplitude_spread,
                     h.log_quantum_rad > 0.0 ? fmt::format(", read in counts of {:.4g} mrad", h.log_quantum_rad * 1e3) : "");
  if (h.predicted)
    out += fmt::format("  predicted:  joint {:.4g} mrad at {:.4g} rad/s as the loop reads it (the loop as it runs, "
                       "simulated{}; the joint itself {:.4g} mrad)\n",
                       h.predicted->read_amplitude_rad * 1e3, h.predicted->read_w_rad_s,
                       h.at_log_reference ? " holding the log's reference" : "", h.predicted->joint_amplitude_rad * 1e3);
  out += fmt::format("  {}: {}\n", h.passed ? "passed" : "FAILED", h.verdict);
  return out;
}

std::string hunting_check_json(const std::string& plant, const std::string& log, const analysis::HuntingCheck& h) {
  const auto num = [](double v) { return detail::json_number(v); };
  const bool checked = h.predicted && !h.quantizer_dominates;
  return fmt::format(
      "{{\"plant\": {}, \"log\": {}, \"log_joint_amplitude_rad\": {}, \"log_w_rad_s\": {}, \"log_periods\": {}, "
      "\"log_quantum_rad\": {}, \"at_log_reference\": {}, \"quantizer_dominates\": {}, \"predicted_joint_amplitude_rad\": {}, \"predicted_w_rad_s\": {}, "
      "\"amplitude_error\": {}, \"frequency_error\": {}, \"tolerance\": {}, \"passed\": {}, \"verdict\": {}}}",
      detail::json_string(plant), detail::json_string(log), num(h.measured.joint_amplitude_rad), num(h.measured.w_rad_s),
      h.measured.periods, num(h.log_quantum_rad), h.at_log_reference ? "true" : "false", h.quantizer_dominates ? "true" : "false",
      h.predicted ? num(h.predicted->read_amplitude_rad) : "null", h.predicted ? num(h.predicted->read_w_rad_s) : "null",
      checked ? num(h.amplitude_error) : "null", checked ? num(h.frequency_error) : "null", num(h.tolerance),
      h.passed ? "true" : "false", detail::json_string(h.verdict));
}

std::string limit_cycle_svg(const std::vector<NicholsCurve>& loops, const std::vector<NicholsCurve>& critical,
                            const std::vector<LimitCycleCase>& cases, const std::string& title) {
  PlotAxis x{-300.0, -60.0, false, "open-loop phase (deg)", {}};
  for (double v = -300.0; v <= -60.0; v += 30.0) x.ticks.push_back(v);
  PlotAxis y{-40.0, 100.0, false, "open-loop gain (dB)", {}};
  SvgPlot plot(x, y, title);
  const LineStyle ref{"#444", 1.0, "6 4", 1.0};
  plot.hline(0.0, ref);
  plot.vline(-180.0, ref);
  plot.vline(-90.0, LineStyle{"#999", 0.8, "2 3", 1.0});
  for (std::size_t i = 0; i < critical.size(); ++i) {
    const LineStyle st{"#7f7f7f", 1.2, i % 2 ? "5 3" : "", 0.9};
    plot.polyline(critical[i].phase_deg, critical[i].gain_db, st);
    // Label each -1/N curve at its low-amplitude end.
    if (!critical[i].phase_deg.empty())
      plot.label(critical[i].phase_deg.front() - 2.0, critical[i].gain_db.front(), critical[i].name, "end", "#555", 9);
  }
  for (std::size_t i = 0; i < loops.size() && i < 12; ++i)
    plot.series(loops[i].phase_deg, loops[i].gain_db, LineStyle{palette(i), 1.8, "", 1.0}, loops[i].name);
  // The cycles: where L(jw) meets -1/N(A).
  std::vector<std::string> notes;
  for (const auto& c : cases) {
    std::size_t li = 0;
    while (li < loops.size() && loops[li].name != c.plant) ++li;
    for (std::size_t k = 0; k < c.result.cycles.size() && k < c.markers.size(); ++k) {
      const auto& cyc = c.result.cycles[k];
      const std::string col = palette(li);
      plot.marker(c.markers[k].first, c.markers[k].second, cyc.stable ? col : "#ffffff", "", cyc.stable ? "circle" : "diamond");
      if (li == 0)  // the first plant's cycles listed beside the chart, to keep it readable
        notes.push_back(fmt::format("{}{:.3f} mrad @ {:.3g} rad/s{}", c.ratio > 0 ? fmt::format("r={:g}: ", c.ratio) : "",
                                    cyc.amplitude_rad * 1e3, cyc.w_rad_s, cyc.stable ? "" : " (unstable)"));
    }
  }
  int stable = 0, unstable = 0;
  for (const auto& c : cases)
    for (const auto& cyc : c.result.cycles) (cyc.stable ? stable : unstable)++;
  plot.side_note("grey: -1/N(A) of each element,", "#555");
  plot.side_note("A increasing from the label", "#555");
  plot.side_note(fmt::format("{} stable, {} unstable cycles", stable, unstable), "#555");
  plot.side_note("(dots: stable, diamonds: unstable)", "#555");
  if (!notes.empty() && !loops.empty()) {
    plot.side_note("");
    plot.side_note(loops.front().name + ":", palette(0));
    for (const auto& n : notes) plot.side_note("  " + n, palette(0));
  }
  return plot.str();
}

std::string hunt_table(const std::string& plant, const std::string& log, const analysis::HuntingCycle& m,
                       const analysis::FrictionFromCycle& f, const analysis::FrictionAgreement* agreement) {
  std::string out = fmt::format("friction of `{}` from the hunting cycle in {}\n", plant, log);
  out += fmt::format("measured:  {:.4g} mrad at {:.4g} rad/s ({} periods, amplitudes within {:.2g} %)\n",
                     m.joint_amplitude_rad * 1e3, m.w_rad_s, m.periods, 100.0 * m.amplitude_spread);
  out += fmt::format("friction:  Coulomb deflection {:.4g} mrad, stiction ratio {:.4g}\n", f.coulomb_deflection_rad * 1e3,
                     f.stiction_ratio);
  if (const auto& g = f.region) {
    out += fmt::format("the loop with it reads {:.4g} mrad at {:.4g} rad/s through the resolver (the joint: {:.4g} mrad, {:.4g} "
                       "rad/s)\n",
                       f.cycle.read_amplitude_rad * 1e3, f.cycle.read_w_rad_s, f.cycle.joint_amplitude_rad * 1e3, f.cycle.w_rad_s);
    out += fmt::format("read through the resolver ({:.4g} mrad a count) the log tells the friction to a region: d from {:.4g} to "
                       "{:.4g} mrad, r from {:.4g} to {:.4g} ({} frictions of a grid of 4 % steps read the log's cycle)\n",
                       g->count_rad * 1e3, g->coulomb_low_rad * 1e3, g->coulomb_high_rad * 1e3, g->ratio_low, g->ratio_high,
                       g->matches);
  } else {
    out += fmt::format("the loop with it settles at {:.4g} mrad, {:.4g} rad/s\n", f.cycle.joint_amplitude_rad * 1e3,
                       f.cycle.w_rad_s);
  }
  if (agreement) out += fmt::format("  {}: {}\n", agreement->agrees ? "agrees" : "DISAGREES", agreement->verdict);
  out += f.region ? "scan (the loop without the resolver, the log's reading taken for the joint: its cycle for each ratio, the "
                    "joint's amplitude over d):\n  ratio   w_rad/s   A/d\n"
                  : "scan (the loop's cycle for each ratio, the joint's amplitude over d):\n  ratio   w_rad/s   A/d\n";
  for (const auto& p : f.scan) out += fmt::format("  {:<7.4g} {:<9.4g} {:.4g}\n", p.ratio, p.w_rad_s, p.joint_amplitude_per_deflection);
  out += fmt::format("for the plant set (loopsmith-files(5)):\n[plant.friction]\ncoulomb_deflection_rad = {}\nstiction_ratio = {}\n",
                     detail::json_number(f.coulomb_deflection_rad, 6), detail::json_number(f.stiction_ratio, 6));
  return out;
}

std::string hunt_json(const std::string& plant, const std::string& log, const analysis::HuntingCycle& m,
                      const analysis::FrictionFromCycle& f, const analysis::FrictionAgreement* agreement) {
  nlohmann::ordered_json j;
  j["plant"] = plant;
  j["log"] = log;
  j["measured"] = {{"joint_amplitude_rad", detail::json_value(m.joint_amplitude_rad)},
                   {"w_rad_s", detail::json_value(m.w_rad_s)},
                   {"periods", m.periods},
                   {"amplitude_spread", detail::json_value(m.amplitude_spread)}};
  j["friction"] = {{"coulomb_deflection_rad", detail::json_value(f.coulomb_deflection_rad)},
                   {"stiction_ratio", detail::json_value(f.stiction_ratio)}};
  j["cycle"] = {{"joint_amplitude_rad", detail::json_value(f.cycle.joint_amplitude_rad)},
                {"w_rad_s", detail::json_value(f.cycle.w_rad_s)},
                {"read_amplitude_rad", f.region ? detail::json_value(f.cycle.read_amplitude_rad) : nlohmann::ordered_json()},
                {"read_w_rad_s", f.region ? detail::json_value(f.cycle.read_w_rad_s) : nlohmann::ordered_json()}};
  if (const auto& g = f.region)
    j["region"] = {{"resolver_count_rad", detail::json_value(g->count_rad)},
                   {"coulomb_deflection_rad", {detail::json_value(g->coulomb_low_rad), detail::json_value(g->coulomb_high_rad)}},
                   {"stiction_ratio", {detail::json_value(g->ratio_low), detail::json_value(g->ratio_high)}},
                   {"matches", g->matches}};
  else
    j["region"] = nullptr;
  if (agreement)
    j["plant_set_friction"] = {{"coulomb_deflection_rad", detail::json_value(agreement->plant_set.coulomb_deflection_rad)},
                               {"stiction_ratio", detail::json_value(agreement->plant_set.stiction_ratio)},
                               {"agrees", agreement->agrees},
                               {"verdict", agreement->verdict}};
  else
    j["plant_set_friction"] = nullptr;
  nlohmann::ordered_json scan = nlohmann::ordered_json::array();
  for (const auto& p : f.scan)
    scan.push_back({{"ratio", detail::json_value(p.ratio)},
                    {"w_rad_s", detail::json_value(p.w_rad_s)},
                    {"joint_amplitude_per_deflection", detail::json_value(p.joint_amplitude_per_deflection)}});
  j["scan"] = scan;
  return j.dump(2) + "\n";
}

}  // namespace loopsmith::report
