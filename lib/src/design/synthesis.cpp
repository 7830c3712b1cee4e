#include "loopsmith/design/synthesis.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <functional>
#include <limits>

#include "detail/nlopt_problem.hpp"
#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/lti/margins.hpp"

namespace loopsmith::design {

const char* to_string(Objective o) {
  switch (o) {
    case Objective::kCrossover: return "crossover";
    case Objective::kPeakSensitivity: return "ms";
    case Objective::kLimitCycle: return "limit-cycle";
  }
  return "?";
}

Objective objective_from_string(const std::string& s) {
  if (s == "crossover") return Objective::kCrossover;
  if (s == "ms") return Objective::kPeakSensitivity;
  if (s == "limit-cycle") return Objective::kLimitCycle;
  throw UsageError("`CompensatorDesignOptions::objective` " + s + ": use crossover, ms or limit-cycle");
}

void DesignSpecs::validate() const {
  auto positive = [](double v, const char* field, const char* unit) {
    if (!(v > 0.0 && std::isfinite(v)))
      throw UsageError(fmt::format("`DesignSpecs::{}` {} must be a positive number of {}", field, v, unit));
  };
  positive(stiffness_counts_per_rad, "stiffness_counts_per_rad", "counts/rad");
  positive(theta_max_rad, "theta_max_rad", "rad");
  positive(drive_limit_counts, "drive_limit_counts", "counts");
  positive(coulomb_deflection_rad, "coulomb_deflection_rad", "rad");
  if (!std::isfinite(gm_min_db)) throw UsageError(fmt::format("`DesignSpecs::gm_min_db` {} must be a finite number of dB", gm_min_db));
  if (!(pm_min_deg >= -180.0 && pm_min_deg < 180.0))
    throw UsageError(fmt::format("`DesignSpecs::pm_min_deg` {} must be a phase margin in [-180, 180) deg", pm_min_deg));
  if (!(stiction_ratio >= 1.0 && std::isfinite(stiction_ratio)))
    throw UsageError(fmt::format("`DesignSpecs::stiction_ratio` {} must be at least 1", stiction_ratio));
  if (!(sample_rate_hz >= 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`DesignSpecs::sample_rate_hz` {} must be a positive number of Hz", sample_rate_hz));
  if (compute_delay_samples != 0 && compute_delay_samples != 1)
    throw UsageError(fmt::format("`DesignSpecs::compute_delay_samples` {} must be 0 or 1", compute_delay_samples));
  if (compute_delay_samples != 0 && sample_rate_hz == 0.0)
    throw UsageError("`DesignSpecs::compute_delay_samples` is a number of periods: it needs `DesignSpecs::sample_rate_hz`");
}

void SynthesisOptions::validate() const {
  if (zeros < 0 || poles < zeros || poles > 6)
    throw UsageError(fmt::format("`SynthesisOptions::zeros` {} `SynthesisOptions::poles` {}: need 0 <= zeros <= poles <= 6",
                                 zeros, poles));
  if (global_evaluations < 100)
    throw UsageError(fmt::format("`SynthesisOptions::global_evaluations` {} must be at least 100", global_evaluations));
  if (local_evaluations < 1) throw UsageError("`SynthesisOptions::local_evaluations` must be at least 1");
  if (!(corner_min_rad_s > 0.0 && corner_max_rad_s > corner_min_rad_s && std::isfinite(corner_max_rad_s)))
    throw UsageError("`SynthesisOptions::corner_min_rad_s` and `corner_max_rad_s` must satisfy 0 < min < max");
  if (!(gain_max_factor >= 1.0 && std::isfinite(gain_max_factor)))
    throw UsageError("`SynthesisOptions::gain_max_factor` must be at least 1");
  if (!(ki_min > 0.0 && ki_max > ki_min && std::isfinite(ki_max)))
    throw UsageError("`SynthesisOptions::ki_min` and `ki_max` must satisfy 0 < min < max");
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Evaluation summarize(std::vector<model::PlantFigures> figs, double dc_gain, const DesignSpecs& specs, Objective objective) {
  Evaluation e;
  e.plants = std::move(figs);
  e.worst_gm_db = e.worst_pm_deg = e.min_crossover_rad_s = kInf;
  e.worst_ms_db = e.max_drive_counts = -kInf;
  e.all_stable = true;
  for (std::size_t i = 0; i < e.plants.size(); ++i) {
    const auto& p = e.plants[i];
    e.all_stable = e.all_stable && p.closed_loop_stable;
    if (p.gain_margin_db < e.worst_gm_db) e.worst_gm_db = p.gain_margin_db, e.worst_gm_plant = i;
    if (p.phase_margin_deg < e.worst_pm_deg) e.worst_pm_deg = p.phase_margin_deg, e.worst_pm_plant = i;
    if (p.ms_db > e.worst_ms_db) e.worst_ms_db = p.ms_db, e.worst_ms_plant = i;
    if (p.w_gain_crossover_rad_s < e.min_crossover_rad_s) e.min_crossover_rad_s = p.w_gain_crossover_rad_s, e.min_crossover_plant = i;
    if (p.drive_peak_counts > e.max_drive_counts) e.max_drive_counts = p.drive_peak_counts, e.max_drive_plant = i;
  }
  e.dc_gain_ok = dc_gain >= specs.stiffness_counts_per_rad * (1.0 - 1e-12);
  e.feasible = e.all_stable && e.dc_gain_ok && e.worst_gm_db >= specs.gm_min_db && e.worst_pm_deg >= specs.pm_min_deg &&
               e.max_drive_counts <= specs.drive_limit_counts;
  // The binding spec: the smallest normalized slack.
  struct Slack {
    double v;
    std::string what;
  };
  std::vector<Slack> s;
  if (!e.all_stable) {
    for (const auto& p : e.plants)
      if (!p.closed_loop_stable) s.push_back({-1e9, fmt::format("closed-loop stability on {}", p.name)});
  }
  if (!e.plants.empty()) {
    s.push_back({(e.worst_gm_db - specs.gm_min_db) / 10.0,
                 fmt::format("gain margin on {} ({:.2f} dB, spec >= {:g} dB)", e.plants[e.worst_gm_plant].name, e.worst_gm_db,
                             specs.gm_min_db)});
    s.push_back({(e.worst_pm_deg - specs.pm_min_deg) / 10.0,
                 fmt::format("phase margin on {} ({:.2f} deg, spec >= {:g} deg)", e.plants[e.worst_pm_plant].name,
                             e.worst_pm_deg, specs.pm_min_deg)});
    s.push_back({std::log10(specs.drive_limit_counts / e.max_drive_counts) * 2.0,
                 fmt::format("drive bound on {} ({:.1f} counts, limit {:g})", e.plants[e.max_drive_plant].name,
                             e.max_drive_counts, specs.drive_limit_counts)});
  }
  s.push_back({std::log10(dc_gain / specs.stiffness_counts_per_rad) * 2.0,
               fmt::format("DC gain ({:.6g} counts/rad, spec >= {:g})", dc_gain, specs.stiffness_counts_per_rad)});
  const auto it = std::min_element(s.begin(), s.end(), [](const Slack& a, const Slack& b) { return a.v < b.v; });
  e.binding = it->what;
  e.objective = objective == Objective::kCrossover ? e.min_crossover_rad_s : e.worst_ms_db;
  return e;
}

// The largest stable predicted limit cycle over the plants (a coarser scan inside the search).
void add_limit_cycles(Evaluation& e, const std::function<analysis::LoopFunction(const model::Plant&)>& loop_of,
                      const std::vector<model::Plant>& plants, const DesignSpecs& specs, bool coarse) {
  const auto el = model::make_stick_slip(specs.coulomb_deflection_rad, specs.stiction_ratio);
  analysis::LimitCycleOptions lo;
  if (coarse) {
    lo.w_points = 300;
    lo.a_points = 80;
  }
  e.max_limit_cycle_rad = 0.0;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const auto r = analysis::find_limit_cycles(*el, loop_of(plants[i]), lo);
    for (const auto& c : r.cycles)
      if (c.stable && c.amplitude_rad > e.max_limit_cycle_rad) {
        e.max_limit_cycle_rad = c.amplitude_rad;
        e.max_limit_cycle_plant = i;
      }
  }
  e.objective = e.max_limit_cycle_rad;
}

model::PlantFigures figures_of(const std::string& name, const lti::Margins& m, double drive) {
  model::PlantFigures f;
  f.name = name;
  f.gain_margin_db = m.gain_margin_db;
  f.phase_margin_deg = m.phase_margin_deg;
  f.ms_db = m.ms_db;
  f.w_gain_crossover_rad_s = m.w_gain_crossover_rad_s;
  f.drive_peak_counts = drive;
  f.closed_loop_stable = m.closed_loop_stable;
  return f;
}

}  // namespace

namespace {

// The plants on the loop's axis, factored once: continuous, or under the ZOH at the rate (the
// matrix exponentials and the zeros' eigenproblem are a synthesis's cost otherwise).
// Each with its delay_s and the loop's: extra_delay_s (a compensator's delay_s) and the
// computation's compute_delay_samples periods.
std::vector<lti::Zpk> prepared(const std::vector<model::Plant>& plants, double T, const DesignSpecs& specs,
                               double extra_delay_s = 0.0) {
  const double delay = extra_delay_s + (T > 0.0 ? specs.compute_delay_samples * T : 0.0);
  std::vector<lti::Zpk> v;
  for (const auto& p : plants) v.push_back(model::loop_plant(p, T, delay));
  return v;
}

// A compensator on the loop's axis judged on the prepared plants.
Evaluation evaluate_on(const lti::Zpk& comp, double dc_gain, const std::vector<model::Plant>& plants,
                       const std::vector<lti::Zpk>& pz, const DesignSpecs& specs, Objective objective, bool verify) {
  analysis::DriveOptions dopt;
  dopt.theta_max_rad = specs.theta_max_rad;
  dopt.limit_counts = specs.drive_limit_counts;
  dopt.verify = verify;
  std::vector<model::PlantFigures> figs;
  figs.reserve(plants.size());
  lti::MarginsOptions mo;
  mo.verify = verify;
  for (std::size_t i = 0; i < plants.size(); ++i) {
    const lti::Zpk L = lti::series(comp, pz[i]);
    const auto m = lti::margins(L, mo);
    if (verify && !m.verified)
      throw NumericalError(fmt::format("{}: the loop's figures disagree with their check: {}", plants[i].name, m.disagreement));
    const analysis::DrivePeak d = analysis::drive_peak(comp, pz[i], dopt);
    if (verify && !d.verified)
      throw NumericalError(fmt::format("{}: the drive peak disagrees with its check: {}", plants[i].name, d.disagreement));
    figs.push_back(figures_of(plants[i].name, m, d.peak_counts));
  }
  Evaluation e = summarize(std::move(figs), dc_gain, specs, objective);
  if (objective == Objective::kLimitCycle)
    add_limit_cycles(
        e, [&](const model::Plant& p) { return analysis::LoopFunction(lti::series(comp, pz[static_cast<std::size_t>(&p - plants.data())])); },
        plants, specs, false);
  return e;
}

lti::Zpk on_axis(const model::Compensator& c, double T) { return T > 0.0 ? lti::tustin(lti::zpk(c.tf), T) : lti::zpk(c.tf); }

}  // namespace

Evaluation evaluate(const model::Compensator& c, const std::vector<model::Plant>& plants, const DesignSpecs& specs,
                    Objective objective) {
  const double T = specs.sample_rate_hz > 0.0 ? 1.0 / specs.sample_rate_hz : 0.0;
  return evaluate_on(on_axis(c, T), c.lead_lag_dc_gain(), plants, prepared(plants, T, specs, c.delay_s), specs, objective, true);
}

Evaluation evaluate(const model::DiscreteCompensator& d, double dc_gain, const std::vector<model::Plant>& plants,
                    const DesignSpecs& specs, Objective objective) {
  return evaluate_on(model::to_w_plane(d), dc_gain, plants, prepared(plants, d.sample_time_s, specs), specs, objective, true);
}

namespace {

struct SynthesisProblem {
  const std::vector<model::Plant>* plants;
  std::vector<lti::Zpk> plant_zpk;  // the plants on the loop's axis, prepared once
  DesignSpecs specs;
  SynthesisOptions opt;
  int n = 0;  // parameters
  int evaluations = 0;
  double best_obj = kInf;
  bool best_feasible = false;
  std::vector<double> best_x;
  double best_violation = kInf;
  std::vector<double> cached_x;
  Evaluation cached;

  model::Compensator decode(const double* x) const {
    model::Compensator c;
    c.form = model::Compensator::Form::kPaper;
    int k = 0;
    c.gain = std::pow(10.0, x[k++]);
    for (int i = 0; i < opt.zeros; ++i) c.zeros_rad_s.push_back(std::pow(10.0, x[k++]));
    for (int i = 0; i < opt.poles; ++i) c.poles_rad_s.push_back(std::pow(10.0, x[k++]));
    std::sort(c.zeros_rad_s.begin(), c.zeros_rad_s.end());
    std::sort(c.poles_rad_s.begin(), c.poles_rad_s.end());
    c.ki = opt.integral ? std::pow(10.0, x[k++]) : 0.0;
    c.tf = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, c.ki);
    return c;
  }

  const Evaluation& eval(const double* x) {
    if (cached_x.size() == static_cast<std::size_t>(n) && std::equal(cached_x.begin(), cached_x.end(), x)) return cached;
    cached_x.assign(x, x + n);
    const model::Compensator c = decode(x);
    const double T = specs.sample_rate_hz > 0.0 ? 1.0 / specs.sample_rate_hz : 0.0;
    cached = evaluate_on(on_axis(c, T), c.lead_lag_dc_gain(), *plants, plant_zpk, specs,
                         opt.objective == Objective::kLimitCycle ? Objective::kCrossover : opt.objective, false);
    if (opt.objective == Objective::kLimitCycle)
      add_limit_cycles(
          cached,
          [&](const model::Plant& p) {
            return analysis::LoopFunction(lti::series(on_axis(c, T), plant_zpk[static_cast<std::size_t>(&p - plants->data())]));
          },
          *plants, specs, true);
    ++evaluations;
    const double obj = objective_value(cached);
    const double viol = violation(cached);
    const bool better = cached.feasible ? (!best_feasible || obj < best_obj) : (!best_feasible && viol < best_violation);
    if (better) {
      best_feasible = cached.feasible;
      best_obj = cached.feasible ? obj : best_obj;
      best_violation = viol;
      best_x = cached_x;
    }
    if (opt.progress && evaluations % 250 == 0) opt.progress(evaluations, best_feasible ? best_obj : kInf, best_feasible);
    return cached;
  }

  // Minimized: crossover -> -log10(min w_gc); Ms -> worst Ms in dB.
  double objective_value(const Evaluation& e) const {
    if (!e.all_stable) return 1e3;
    if (opt.objective == Objective::kCrossover)
      return std::isfinite(e.min_crossover_rad_s) && e.min_crossover_rad_s > 0 ? -std::log10(e.min_crossover_rad_s) : 1e3;
    if (opt.objective == Objective::kLimitCycle)
      return e.max_limit_cycle_rad > 0.0 ? std::log10(e.max_limit_cycle_rad) : -10.0;
    return std::isfinite(e.worst_ms_db) ? e.worst_ms_db : 1e3;
  }

  // Constraints c <= 0, normalized to comparable scales.
  std::vector<double> constraints(const Evaluation& e) const {
    auto fin = [](double v) { return std::isfinite(v) ? v : (v > 0 ? 1e3 : -1e3); };
    std::vector<double> c;
    for (const auto& p : e.plants) {
      if (!p.closed_loop_stable) {
        c.push_back(10.0);
        c.push_back(10.0);
        c.push_back(10.0);
        continue;
      }
      c.push_back(std::min(fin((specs.gm_min_db - p.gain_margin_db) / 10.0), 10.0));
      c.push_back(std::min(fin((specs.pm_min_deg - p.phase_margin_deg) / 10.0), 10.0));
      c.push_back(std::min(fin(2.0 * std::log10(p.drive_peak_counts / specs.drive_limit_counts)), 10.0));
    }
    return c;
  }

  double violation(const Evaluation& e) const {
    double v = 0.0;
    for (double c : constraints(e)) v += std::max(c, 0.0);
    return v;
  }
};

}  // namespace

SynthesisResult synthesize(const std::vector<model::Plant>& plants, const DesignSpecs& specs, const SynthesisOptions& opt,
                           const model::Compensator* baseline) {
  specs.validate();
  opt.validate();
  if (plants.empty()) throw UsageError("no plants to design for");
  SynthesisProblem pb;
  pb.plants = &plants;
  pb.plant_zpk = prepared(plants, specs.sample_rate_hz > 0.0 ? 1.0 / specs.sample_rate_hz : 0.0, specs);
  pb.specs = specs;
  pb.opt = opt;
  pb.n = 1 + opt.zeros + opt.poles + (opt.integral ? 1 : 0);
  const unsigned n = static_cast<unsigned>(pb.n);
  std::vector<double> lo, hi;
  lo.push_back(std::log10(specs.stiffness_counts_per_rad));
  hi.push_back(std::log10(specs.stiffness_counts_per_rad * opt.gain_max_factor));
  for (int i = 0; i < opt.zeros + opt.poles; ++i) {
    lo.push_back(std::log10(opt.corner_min_rad_s));
    hi.push_back(std::log10(opt.corner_max_rad_s));
  }
  if (opt.integral) {
    lo.push_back(std::log10(opt.ki_min));
    hi.push_back(std::log10(opt.ki_max));
  }
  const unsigned m = static_cast<unsigned>(3 * plants.size());
  const std::vector<double> tol(m, 1e-9);

  // A starting point: the baseline when it has this structure, else the middle of the box.
  std::vector<double> x0(n);
  for (unsigned i = 0; i < n; ++i) x0[i] = 0.5 * (lo[i] + hi[i]);
  bool have_baseline = false;
  if (baseline && baseline->form == model::Compensator::Form::kPaper &&
      static_cast<int>(baseline->zeros_rad_s.size()) == opt.zeros &&
      static_cast<int>(baseline->poles_rad_s.size()) == opt.poles && (baseline->ki != 0.0) == opt.integral) {
    std::size_t k = 0;
    x0[k++] = std::log10(baseline->gain);
    for (double z : baseline->zeros_rad_s) x0[k++] = std::log10(z);
    for (double p : baseline->poles_rad_s) x0[k++] = std::log10(p);
    if (opt.integral) x0[k++] = std::log10(baseline->ki);
    have_baseline = true;
    for (unsigned i = 0; i < n; ++i) x0[i] = std::clamp(x0[i], lo[i], hi[i]);
    pb.eval(x0.data());
  }

  // Global: ISRES, seeded.
  nlopt::srand(opt.seed);
  const auto objective = [&pb](const double* x) { return pb.objective_value(pb.eval(x)); };
  const auto constraints = [&pb, m](const double* x, double* c) {
    const auto v = pb.constraints(pb.eval(x));
    for (unsigned i = 0; i < m; ++i) c[i] = i < v.size() ? v[i] : 0.0;
  };
  {
    detail::NloptProblem g(nlopt::GN_ISRES, n);
    g.opt().set_lower_bounds(lo);
    g.opt().set_upper_bounds(hi);
    g.set_objective(objective);
    g.add_constraints(constraints, tol);
    g.opt().set_maxeval(opt.global_evaluations);
    g.opt().set_population(static_cast<unsigned>(20 * (n + 1)));
    std::vector<double> x = x0;
    double f = 0.0;
    g.minimize(x, f);  // the best point is kept by pb, whatever the stop
  }
  // Local: COBYLA from the best point so far, and from the baseline.
  std::vector<std::vector<double>> starts;
  if (!pb.best_x.empty()) starts.push_back(pb.best_x);
  if (have_baseline) starts.push_back(x0);
  for (const auto& s : starts) {
    detail::NloptProblem l(nlopt::LN_COBYLA, n);
    l.opt().set_lower_bounds(lo);
    l.opt().set_upper_bounds(hi);
    l.set_objective(objective);
    l.add_constraints(constraints, tol);
    l.opt().set_maxeval(opt.local_evaluations);
    l.opt().set_xtol_rel(1e-6);
    l.opt().set_initial_step(std::vector<double>(n, 0.1));
    std::vector<double> x = s;
    double f = 0.0;
    l.minimize(x, f);
  }
  SynthesisResult r;
  r.evaluations = pb.evaluations;
  if (pb.best_x.empty()) pb.eval(x0.data());
  r.design = pb.decode(pb.best_x.data());
  r.design.name = "synthesized";
  r.evaluation = evaluate(r.design, plants, specs, opt.objective);
  r.feasible = r.evaluation.feasible;
  // Parameters on the box: the search could not go further, and the user should know.
  for (unsigned i = 0; i < n; ++i) {
    const double x = pb.best_x[i];
    const bool at_lo = x <= lo[i] + 4.3e-4, at_hi = x >= hi[i] - 4.3e-4;  // 0.1 % in log10
    // The gain's lower bound is the stiffness spec itself, not a limit of the search.
    if ((!at_lo && !at_hi) || (i == 0 && !at_hi)) continue;
    std::string what, field;
    const int zi = static_cast<int>(i) - 1;
    if (i == 0) {
      what = fmt::format("the gain {:.6g} counts/rad", std::pow(10.0, x));
      field = "`SynthesisOptions::gain_max_factor`";
    } else if (zi < opt.zeros + opt.poles) {
      what = zi < opt.zeros ? fmt::format("zero {} = {:.6g} rad/s", zi + 1, std::pow(10.0, x))
                            : fmt::format("pole {} = {:.6g} rad/s", zi - opt.zeros + 1, std::pow(10.0, x));
      field = at_lo ? "`SynthesisOptions::corner_min_rad_s`" : "`SynthesisOptions::corner_max_rad_s`";
    } else {
      what = fmt::format("ki = {:.6g} counts/(rad s)", std::pow(10.0, x));
      field = at_lo ? "`SynthesisOptions::ki_min`" : "`SynthesisOptions::ki_max`";
    }
    r.on_bounds.push_back(fmt::format("{} is on the {} bound of the search ({})", what, at_lo ? "lower" : "upper", field));
  }
  return r;
}

}  // namespace loopsmith::design
