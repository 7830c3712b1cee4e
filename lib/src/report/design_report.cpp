#include "report/json.hpp"
#include "report/shown.hpp"
#include "loopsmith/report/design_report.hpp"

#include "report/intervals.hpp"

#include <algorithm>

#include <cmath>
#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <numbers>
#include <utility>
#include <vector>

namespace loopsmith::report {
namespace {

using design::Evaluation;
using model::Compensator;

std::string list(const std::vector<double>& v) {
  std::string s;
  for (std::size_t i = 0; i < v.size(); ++i) s += fmt::format("{}{:.6g}", i ? ", " : "", v[i]);
  return s.empty() ? "-" : s;
}

std::string fig(double v, const char* spec) { return detail::cell(v, spec); }


nlohmann::ordered_json design_json(const Compensator& c, const Evaluation& e) {
  nlohmann::ordered_json j;
  j["name"] = c.name;
  j["gain"] = detail::json_value(c.gain);
  j["zeros_rad_s"] = c.zeros_rad_s;
  j["poles_rad_s"] = c.poles_rad_s;
  j["ki"] = detail::json_value(c.ki);
  j["feasible"] = e.feasible;
  j["binding"] = e.binding;
  j["objective_value"] = detail::json_value(e.objective);
  j["worst_gain_margin_db"] = detail::json_value(e.worst_gm_db);
  j["worst_phase_margin_deg"] = detail::json_value(e.worst_pm_deg);
  j["worst_ms_db"] = detail::json_value(e.worst_ms_db);
  j["min_w_gain_crossover_rad_s"] = detail::json_value(e.min_crossover_rad_s);
  j["max_drive_peak_counts"] = detail::json_value(e.max_drive_counts);
  j["max_limit_cycle_rad"] = detail::json_value(e.max_limit_cycle_rad);
  nlohmann::ordered_json ps = nlohmann::ordered_json::array();
  for (const auto& p : e.plants)
    ps.push_back({{"name", p.name},
                  {"gain_margin_db", detail::json_value(p.gain_margin_db)},
                  {"phase_margin_deg", detail::json_value(p.phase_margin_deg)},
                  {"ms_db", detail::json_value(p.ms_db)},
                  {"w_gain_crossover_rad_s", detail::json_value(p.w_gain_crossover_rad_s)},
                  {"drive_peak_counts", detail::json_value(p.drive_peak_counts)},
                  {"closed_loop_stable", p.closed_loop_stable}});
  j["plants"] = ps;
  return j;
}

const char* objective_words(design::Objective o) {
  switch (o) {
    case design::Objective::kCrossover: return "widest worst-case gain crossover";
    case design::Objective::kPeakSensitivity: return "smallest worst-case peak sensitivity";
    case design::Objective::kLimitCycle: return "smallest predicted friction limit cycle";
  }
  return "?";
}

}  // namespace

std::string design_json(const design::CompensatorDesign& d, const design::CompensatorDesignOptions& o,
                        const std::string& plant_set, const GainFileNote& gains) {
  const auto& specs = o.specs;
  nlohmann::ordered_json j;
  j["plant_set"] = plant_set;
  j["sample_rate_hz"] = specs.sample_rate_hz > 0 ? detail::json_value(specs.sample_rate_hz) : nlohmann::ordered_json(nullptr);
  j["specs"] = {{"stiffness_counts_per_rad", detail::json_value(specs.stiffness_counts_per_rad)},
                {"gm_min_db", detail::json_value(specs.gm_min_db)},
                {"pm_min_deg", detail::json_value(specs.pm_min_deg)},
                {"theta_max_rad", detail::json_value(specs.theta_max_rad)},
                {"drive_limit_counts", detail::json_value(specs.drive_limit_counts)}};
  j["objective"] = d.synthesized ? design::to_string(o.objective) : "given";
  j["evaluations"] = d.evaluations;
  j["on_bounds"] = d.on_bounds;
  j["baseline"] = d.baseline ? design_json(*d.baseline, *d.baseline_evaluation) : nlohmann::ordered_json(nullptr);
  j["design"] = design_json(d.design, d.verdict());
  if (d.discrete) {
    const auto& e = d.discretization_error;
    j["discrete"] = {{"method", model::to_string(d.discrete->method)},
                     {"prewarp_rad_s", detail::json_value(d.discrete->prewarp_rad_s)},
                     {"sections", d.discrete->sections.size()},
                     {"max_gain_error_db", detail::json_value(e.max_gain_db)},
                     {"max_phase_error_deg", detail::json_value(e.max_phase_deg)},
                     {"up_to_rad_s", detail::json_value(e.w_max_rad_s)},
                     {"to_nyquist", {{"max_gain_excess_db", detail::json_value(d.discretization_error_nyquist.max_gain_excess_db)},
                                     {"max_phase_error_deg", detail::json_value(d.discretization_error_nyquist.max_phase_deg)},
                                     {"up_to_rad_s", detail::json_value(d.discretization_error_nyquist.w_max_rad_s)}}},
                     {"fallback", d.discretization_fallback.empty() ? nlohmann::ordered_json(nullptr)
                                                                    : nlohmann::ordered_json(d.discretization_fallback)}};
  }
  if (o.confidence && d.intervals && d.drive_intervals) {
    nlohmann::ordered_json c;
    c["confidence"] = o.confidence->confidence;
    c["samples"] = o.confidence->samples;
    c["region_plants"] = d.region_plants;
    nlohmann::ordered_json plants = nlohmann::ordered_json::array();
    for (std::size_t i = 0; i < d.intervals->loops.size(); ++i) {
      const auto& l = d.intervals->loops[i];
      const auto& dr = d.drive_intervals->plants[i];
      nlohmann::ordered_json p;
      p["name"] = l.name;
      if (l.uncertain) {
        p["gain_margin_db"] = nlohmann::ordered_json::parse(detail::interval_json(l.gm_db));
        p["phase_margin_deg"] = nlohmann::ordered_json::parse(detail::interval_json(l.pm_deg));
        p["drive_peak_counts"] = nlohmann::ordered_json::parse(detail::interval_json(dr.peak_counts));
        p["events"] = l.events;
      } else {
        p["exact_because"] = l.why_not.empty() ? "the plant set gives no uncertainty" : l.why_not;
      }
      plants.push_back(p);
    }
    c["plants"] = plants;
    c["failures"] = d.confidence_failures;
    j["confidence"] = c;
  }
  j["pass"] = d.pass();
  j["gain_file"] = gains.written ? nlohmann::ordered_json(gains.path) : nlohmann::ordered_json(nullptr);
  return j.dump(2) + "\n";
}

std::string design_table(const design::CompensatorDesign& d, const design::CompensatorDesignOptions& o,
                         const std::string& plant_set, std::size_t plant_count, unsigned seed,
                         const GainFileNote& gains) {
  const auto& specs = o.specs;
  std::string out;
  out += fmt::format("design-comp: {} plants from {}; {}\n", plant_count, plant_set,
                     specs.sample_rate_hz > 0 ? fmt::format("loop sampled at {:g} Hz", specs.sample_rate_hz)
                                              : std::string("continuous loop"));
  out += fmt::format("specs: DC gain >= {:g} counts/rad, GM >= {:g} dB, PM >= {:g} deg, drive <= {:g} counts at {:.4g} deg\n",
                     specs.stiffness_counts_per_rad, specs.gm_min_db, specs.pm_min_deg, specs.drive_limit_counts,
                     specs.theta_max_rad * 180.0 / std::numbers::pi);
  if (o.objective == design::Objective::kLimitCycle)
    out += fmt::format("friction: stick-slip, d = {:g} mrad, stiction ratio {:g}\n", specs.coulomb_deflection_rad * 1e3,
                       specs.stiction_ratio);
  out += d.synthesized ? fmt::format("objective: {} ({} evaluations, seed {})\n\n", objective_words(o.objective),
                                     d.evaluations, seed)
                       : std::string("design given (--from)\n\n");
  std::vector<std::pair<std::string, std::pair<const Compensator*, const Evaluation*>>> cols;
  if (d.baseline) cols.push_back({d.baseline->name + " (baseline)", {&*d.baseline, &*d.baseline_evaluation}});
  // The design's figures as it runs (the sections at the rate), as in JSON and the gain file.
  cols.push_back({d.synthesized ? std::string("synthesized") : d.design.name, {&d.design, &d.verdict()}});
  auto row = [&](const std::string& label, auto f) {
    std::string r = fmt::format("{:<26}", label);
    for (const auto& c : cols) r += fmt::format("  {:<24}", f(*c.second.first, *c.second.second));
    out += r + "\n";
  };
  std::string head = fmt::format("{:<26}", "");
  for (const auto& c : cols) head += fmt::format("  {:<24}", c.first);
  out += head + "\n";
  auto pn = [](const Evaluation& e, std::size_t i) { return i < e.plants.size() ? e.plants[i].name : ""; };
  row("gain [counts/rad]", [](const Compensator& c, const Evaluation&) { return fmt::format("{:.6g}", c.gain); });
  row("zeros [rad/s]", [](const Compensator& c, const Evaluation&) { return list(c.zeros_rad_s); });
  row("poles [rad/s]", [](const Compensator& c, const Evaluation&) { return list(c.poles_rad_s); });
  row("ki [counts/(rad s)]", [](const Compensator& c, const Evaluation&) { return fmt::format("{:.6g}", c.ki); });
  row("worst GM [dB]", [&](const Compensator&, const Evaluation& e) {
    return fig(e.worst_gm_db, "{:.3f}") + " (" + pn(e, e.worst_gm_plant) + ")";
  });
  row("worst PM [deg]", [&](const Compensator&, const Evaluation& e) {
    return fig(e.worst_pm_deg, "{:.3f}") + " (" + pn(e, e.worst_pm_plant) + ")";
  });
  row("worst Ms [dB]", [&](const Compensator&, const Evaluation& e) {
    return fig(e.worst_ms_db, "{:.3f}") + " (" + pn(e, e.worst_ms_plant) + ")";
  });
  row("min crossover [rad/s]", [&](const Compensator&, const Evaluation& e) {
    return fig(e.min_crossover_rad_s, "{:.5g}") + " (" + pn(e, e.min_crossover_plant) + ")";
  });
  row("max drive [counts]", [&](const Compensator&, const Evaluation& e) {
    return fig(e.max_drive_counts, "{:.1f}") + " (" + pn(e, e.max_drive_plant) + ")";
  });
  if (o.objective == design::Objective::kLimitCycle)
    row("largest cycle [mrad]", [&](const Compensator&, const Evaluation& e) {
      return e.max_limit_cycle_rad > 0 ? fmt::format("{:.4f} ({})", e.max_limit_cycle_rad * 1e3, pn(e, e.max_limit_cycle_plant))
                                       : std::string("none");
    });
  row("meets specs", [](const Compensator&, const Evaluation& e) { return std::string(e.feasible ? "yes" : "NO"); });
  if (!d.verdict().feasible) out += fmt::format("\nbinding: {}\n", d.verdict().binding);
  for (const auto& b : d.on_bounds) out += fmt::format("note: {}: the best design may lie beyond it\n", b);
  if (d.discrete) {
    const auto& disc = *d.discrete;
    const auto& derr = d.discretization_error;
    const auto& nerr = d.discretization_error_nyquist;
    out += fmt::format("\nas it runs: {}{} at {:g} Hz, {} section(s){}; discretization error to {:.4g} rad/s: {:.3f} dB, {:.3f} deg; "
                       "to Nyquist ({:.4g} rad/s): gain at most {:.3f} dB above, {:.3f} deg\n",
                       model::to_string(disc.method),
                       disc.prewarp_rad_s > 0 ? fmt::format(" prewarped at {:.4g} rad/s", disc.prewarp_rad_s) : "",
                       specs.sample_rate_hz, disc.sections.size(), disc.ki != 0.0 ? " + integral" : "", derr.w_max_rad_s,
                       detail::Shown{derr.max_gain_db}, detail::Shown{derr.max_phase_deg}, nerr.w_max_rad_s,
                       detail::Shown{nerr.max_gain_excess_db}, detail::Shown{nerr.max_phase_deg});
    if (!d.discretization_fallback.empty()) out += "note: " + d.discretization_fallback + "\n";
    out += fmt::format("{:<12}  {:>8}  {:>8}  {:>7}  {:>10}  {:>12}  {}\n", "plant", "GM_dB", "PM_deg", "Ms_dB",
                       "w_gc_rad/s", "drive_counts", "stable");
    for (const auto& p : d.running->plants)
      out += fmt::format("{:<12}  {:>8}  {:>8}  {:>7}  {:>10}  {:>12}  {}\n", p.name, fig(p.gain_margin_db, "{:.3f}"),
                         fig(p.phase_margin_deg, "{:.3f}"), fig(p.ms_db, "{:.3f}"), fig(p.w_gain_crossover_rad_s, "{:.5g}"),
                         fig(p.drive_peak_counts, "{:.1f}"), p.closed_loop_stable ? "yes" : "NO");
  }
  if (o.confidence && d.intervals && d.drive_intervals) {
    std::size_t wname = 5;
    for (const auto& l : d.intervals->loops) wname = std::max(wname, l.name.size());
    if (d.region_plants == 0)
      out += "\nwith the identification's uncertainty: the plant set gives none; designed and checked on the plants as they are\n";
    else
      out += fmt::format("\nwith the identification's uncertainty: designed on the plants and {} plant(s) of their {:g} % "
                         "regions; checked {} on the plants' clouds\n",
                         d.region_plants, 100.0 * o.confidence->confidence, d.discrete ? "as it runs" : "continuous");
    out += detail::margin_intervals_table(*d.intervals, wname);
    out += detail::drive_intervals_table(*d.drive_intervals, wname);
    if (d.confidence_failures.empty())
      out += fmt::format("meets specs with {:g} % confidence: yes\n", 100.0 * o.confidence->confidence);
    else
      for (const auto& f : d.confidence_failures) out += "fails: " + f + "\n";
  }
  if (!gains.path.empty())
    out += gains.written ? fmt::format("\ngain file: {} (joint \"{}\"){}\n", gains.path, gains.joint,
                                       d.pass() ? "" : " -- written with --force although a check fails")
                         : std::string("\nno gain file written: the design fails a check (--force writes it anyway)\n");
  return out;
}

}  // namespace loopsmith::report
