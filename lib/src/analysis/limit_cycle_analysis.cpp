// Fig. 8 over a plant set (analyze_limit_cycles) and its check: the loop over plants and
// elements that df-limitcycle runs.
#include <cmath>
#include <fmt/format.h>
#include <numbers>

#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"

#include <algorithm>
#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/lti/margins.hpp"
#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::analysis {

std::vector<ElementCase> stick_slip_family(double d, const std::vector<double>& ratios) {
  std::vector<ElementCase> v;
  for (double r : ratios) v.push_back({model::make_stick_slip(d, r), r});
  return v;
}

void LimitCycleAnalysisOptions::validate() const {
  model::require_delay(loop_delay_s, "LimitCycleAnalysisOptions::loop_delay_s");
  if (!(sample_rate_hz >= 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`LimitCycleAnalysisOptions::sample_rate_hz` {} must be a positive number of Hz",
                                 sample_rate_hz));
  if (discrete && !model::runs_at(*discrete, sample_rate_hz))
    throw UsageError(fmt::format("`LimitCycleAnalysisOptions::sample_rate_hz` {:g} Hz is not the rate of the sections "
                                 "the loop runs ({:g} Hz)",
                                 sample_rate_hz, 1.0 / discrete->sample_time_s));
  if ((exact || simulate) && sample_rate_hz <= 0.0)
    throw UsageError("the exact and simulated cycles run the loop as it runs: give `LimitCycleAnalysisOptions::sample_rate_hz`");
  if (noise_rad != 0.0 && !simulate && !exact)
    throw UsageError("`LimitCycleAnalysisOptions::noise_rad` is the rig's measurement in the simulated loop and about the "
                     "exact orbit: with `LimitCycleAnalysisOptions::simulate` or `LimitCycleAnalysisOptions::exact`");
  if (resolver_bits != 0 && !simulate && !exact)
    throw UsageError("`LimitCycleAnalysisOptions::resolver_bits` is how the simulated loop and the exact orbit read the joint: "
                     "with `LimitCycleAnalysisOptions::simulate` or `LimitCycleAnalysisOptions::exact`");
  if (!(noise_rad >= 0.0 && std::isfinite(noise_rad)))
    throw UsageError(fmt::format("`LimitCycleAnalysisOptions::noise_rad` {} must be a finite angle >= 0", noise_rad));
  if (resolver_bits != 0 && (resolver_bits < 2 || resolver_bits > 24))
    throw UsageError(fmt::format("`LimitCycleAnalysisOptions::resolver_bits` {} must be 2 to 24 (0: none)", resolver_bits));
  if (!std::isfinite(reference_rad))
    throw UsageError(fmt::format("`LimitCycleAnalysisOptions::reference_rad` {} must be a finite angle", reference_rad));
  if (servo) servo->validate("LimitCycleAnalysisOptions::servo");
}

LimitCycleAnalysis analyze_limit_cycles(const std::vector<model::Plant>& plants, const model::Compensator& comp,
                                        const std::vector<ElementCase>& elements, const LimitCycleAnalysisOptions& o) {
  return analyze_limit_cycles(plants, comp, std::vector<std::vector<ElementCase>>(plants.size(), elements), o);
}

LimitCycleAnalysis analyze_limit_cycles(const std::vector<model::Plant>& plants, const model::Compensator& comp,
                                        const std::vector<std::vector<ElementCase>>& per_plant, const LimitCycleAnalysisOptions& o) {
  o.validate();
  if (per_plant.size() != plants.size()) throw UsageError("analyze_limit_cycles: one element list a plant");
  const double T = o.sample_rate_hz > 0.0 ? 1.0 / o.sample_rate_hz : 0.0;
  CycleSimOptions so;
  so.sample_rate_hz = o.sample_rate_hz;
  so.discrete = o.discrete;
  so.servo = o.servo;
  so.noise_rad = o.noise_rad;
  so.resolver_bits = o.resolver_bits;
  so.seed = o.seed;
  so.reference_rad = o.reference_rad;
  LimitCycleAnalysis a;
  for (std::size_t pi = 0; pi < plants.size(); ++pi) {
    const model::Plant& p = plants[pi];
    const std::vector<ElementCase>& elements = per_plant[pi];
    const lti::Zpk c = o.discrete ? model::to_w_plane(*o.discrete) : T > 0.0 ? lti::tustin(lti::zpk(comp.tf), T) : lti::zpk(comp.tf);
    const LoopFunction L(lti::series(c, model::loop_plant(p, T, o.loop_delay_s)));
    so.input_delay_s = p.delay_s + o.loop_delay_s;
    const LoopShape shape(L.zpk);
    const lti::StabilityVerdict linear = lti::closed_loop_stability(L.zpk);
    if (!linear.verified)
      throw NumericalError(fmt::format("{}: the linear loop's stability: {}", p.name, linear.disagreement));
    for (const auto& el : elements) {
      LimitCycleCase c;
      c.plant = p.name;
      c.plant_index = pi;
      c.nonlinearity = el.element;
      c.ratio = el.ratio;
      c.element = el.element->name();
      c.joint_output = el.element->output_is_joint();
      c.linear_stable = linear.stable;
      c.result = find_limit_cycles(*el.element, L, o.search);
      for (auto& y : c.result.cycles) {
        if (o.simulate) y.simulated = simulate_cycle(comp, p.tf, *el.element, y, so);
        if (o.exact) y.exact = exact_cycle(comp, p.tf, *el.element, y, so);
        const auto pt = shape.at(y.w_rad_s);
        c.markers.emplace_back(pt.phase_deg, pt.gain_db);
      }
      a.cases.push_back(std::move(c));
    }
    if (o.curves) {
      NicholsCurve nc{p.name, {}, {}};
      for (double w : lti::log_grid(1e-3, T > 0 ? 0.999 * std::numbers::pi / T : 1e3, 800)) {
        const auto pt = shape.at(w);
        nc.phase_deg.push_back(pt.phase_deg);
        nc.gain_db.push_back(pt.gain_db);
      }
      a.loops.push_back(std::move(nc));
    }
  }
  if (o.curves) {
    std::vector<std::string> drawn;  // each element once, however many plants it is with
    for (const auto& elements : per_plant)
      for (const auto& el : elements) {
        if (std::find(drawn.begin(), drawn.end(), el.element->name()) != drawn.end()) continue;
        drawn.push_back(el.element->name());
        const double a0 = el.element->threshold() > 0 ? el.element->threshold() * 1.0001 : 1e-6;
        NicholsCurve cc = critical_locus(*el.element, a0, 1e3, 300);
        cc.name = el.ratio > 0 ? fmt::format("r={:g}", el.ratio) : el.element->name();
        a.critical.push_back(std::move(cc));
      }
  }
  return a;
}

std::vector<std::string> check_limit_cycles(const LimitCycleAnalysis& a, double max_amplitude_rad) {
  std::vector<std::string> fails;
  std::string last_unstable;
  for (const auto& c : a.cases)
    if (!c.linear_stable && c.plant != last_unstable) {
      fails.push_back(fmt::format("{}: the linear loop is unstable (the element as a unit gain): no cycle amplitude "
                                  "can be vouched for",
                                  c.plant));
      last_unstable = c.plant;
    }
  for (const auto& c : a.cases)
    for (const auto& y : c.result.cycles)
      if (y.stable && y.amplitude_rad > max_amplitude_rad)
        fails.push_back(fmt::format("{}{}: stable cycle of {:.4g} rad > {:g} rad", c.plant,
                                    c.ratio > 0 ? fmt::format(", ratio {:g}", c.ratio) : "", y.amplitude_rad,
                                    max_amplitude_rad));
  return fails;
}

}  // namespace loopsmith::analysis
