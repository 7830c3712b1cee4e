#include "loopsmith/design/compensator_design.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include <string>
#include <vector>

#include "loopsmith/error.hpp"

namespace loopsmith::design {

void RuntimeSettings::validate() const {
  if (!(output_limit_counts > 0.0 && std::isfinite(output_limit_counts)))
    throw UsageError(fmt::format("`RuntimeSettings::output_limit_counts` {} must be a positive number of counts", output_limit_counts));
  if (!(integral_limit_counts >= 0.0 && std::isfinite(integral_limit_counts)))
    throw UsageError(fmt::format("`RuntimeSettings::integral_limit_counts` {} must not be negative", integral_limit_counts));
  if (!(integral_sign_change_factor >= 0.0 && integral_sign_change_factor <= 1.0))
    throw UsageError(fmt::format("`RuntimeSettings::integral_sign_change_factor` {} must be in [0, 1]", integral_sign_change_factor));
}

void CompensatorDesignOptions::validate() const {
  specs.validate();
  const auto& d = discretize;
  if (d.prewarp_rad_s != 0.0 || d.auto_prewarp) {
    if (d.method != model::Discretization::kTustin)
      throw UsageError("`DiscretizeOptions::prewarp_rad_s` is for the tustin discretization");
    if (!d.auto_prewarp && !(d.prewarp_rad_s > 0.0 && (specs.sample_rate_hz <= 0.0 ||
                                                        d.prewarp_rad_s < std::numbers::pi * specs.sample_rate_hz)))
      throw UsageError(fmt::format("`DiscretizeOptions::prewarp_rad_s` {} must be between 0 and the Nyquist frequency", d.prewarp_rad_s));
  }
}

namespace {

// What makes the loop run by a's sections worse than by b's on a checked figure ("" when none):
// the worst GM, PM and Ms over the plants, the largest drive peak, stability, and the limit
// cycle when it is the objective. Differences under half the reports' last digit do not count.
// What is worse in a than in b (the running loop of a map against Tustin's), with the gain
// excess over the continuous design to Nyquist of each (ea, eb, dB), as one phrase.
std::string worse_than(const Evaluation& a, const Evaluation& b, double ea, double eb) {
  std::vector<std::string> w;
  if (!a.all_stable && b.all_stable) w.push_back("a closed loop unstable");
  if (a.worst_gm_db < b.worst_gm_db - 5e-4) w.push_back(fmt::format("the worst GM {:.3f} dB against {:.3f}", a.worst_gm_db, b.worst_gm_db));
  if (a.worst_pm_deg < b.worst_pm_deg - 5e-4)
    w.push_back(fmt::format("the worst PM {:.3f} deg against {:.3f}", a.worst_pm_deg, b.worst_pm_deg));
  if (a.worst_ms_db > b.worst_ms_db + 5e-4) w.push_back(fmt::format("the worst Ms {:.3f} dB against {:.3f}", a.worst_ms_db, b.worst_ms_db));
  if (a.max_drive_counts > b.max_drive_counts * (1.0 + 1e-4) + 0.05)
    w.push_back(fmt::format("the drive peak {:.1f} counts against {:.1f}", a.max_drive_counts, b.max_drive_counts));
  if (std::isfinite(a.max_limit_cycle_rad) && std::isfinite(b.max_limit_cycle_rad) &&
      a.max_limit_cycle_rad > b.max_limit_cycle_rad * (1.0 + 1e-4))
    w.push_back(fmt::format("the limit cycle {:.4g} rad against {:.4g}", a.max_limit_cycle_rad, b.max_limit_cycle_rad));
  // The loop that runs sees every frequency up to Nyquist: a gain peak above the design's band
  // (a fit pole near z = -1) is drive and noise even where no checked figure falls.
  if (ea > eb + 1.0) w.push_back(fmt::format("the gain up to {:.1f} dB above the continuous design's below Nyquist against {:.1f}", ea, eb));
  std::string s;
  for (std::size_t i = 0; i < w.size(); ++i) s += (i ? (i + 1 == w.size() ? " and " : ", ") : "") + w[i];
  return s;
}

}  // namespace

// The probabilistic checks of a design on the set's clouds, on the loop as it runs (its sections
// at the rate, the computation's delay) or the continuous one: as nichols and qft-drive
// --confidence make them.
void check_with_confidence(CompensatorDesign& r, const std::vector<model::Plant>& set, const CompensatorDesignOptions& o,
                           std::size_t region) {
  const analysis::UncertaintyOptions& u = *o.confidence;
  r.region_plants = region;
  const double fs = o.specs.sample_rate_hz;
  const double loop_delay = fs > 0.0 ? o.specs.compute_delay_samples / fs : 0.0;
  analysis::NicholsOptions no;
  no.sample_rate_hz = fs;
  no.discrete = r.discrete;
  no.loop_delay_s = loop_delay;
  const auto nominal = analysis::analyze_nichols(set, &r.design.tf, no);
  r.intervals = analysis::analyze_uncertainty(set, &r.design.tf, no, u);
  analysis::Requirements req;
  req.gm_db = o.specs.gm_min_db;
  req.pm_deg = o.specs.pm_min_deg;
  r.confidence_failures = analysis::check_requirements(*r.intervals, nominal, req);
  analysis::DriveOptions d;
  d.sample_rate_hz = fs;
  d.discrete = r.discrete;
  d.theta_max_rad = o.specs.theta_max_rad;
  d.limit_counts = o.specs.drive_limit_counts;
  d.loop_delay_s = loop_delay;
  const auto drive = analysis::analyze_drive(set, r.design.tf, d);
  r.drive_intervals = analysis::analyze_drive_uncertainty(set, r.design.tf, d, u);
  for (auto& f : analysis::check_drive(*r.drive_intervals, drive)) r.confidence_failures.push_back(std::move(f));
}

CompensatorDesign design_compensator(const std::vector<model::Plant>& set, const CompensatorDesignOptions& o,
                                     const model::Compensator* given, const model::Compensator* baseline) {
  o.validate();
  // With a confidence, the design is made (and judged) on the set and its region's plants.
  std::vector<model::Plant> plants = set;
  std::size_t region = 0;
  if (o.confidence) {
    const auto extra = analysis::region_axis_plants(set, *o.confidence);
    region = extra.size();
    plants.insert(plants.end(), extra.begin(), extra.end());
  }
  // A sampled loop runs its sections and nothing else: a given design's delay_s would be judged
  // and then not run.
  if (given && given->delay_s != 0.0 && o.specs.sample_rate_hz > 0.0)
    throw UsageError(fmt::format("the given compensator has delay_s = {:g} s, which the loop sampled at {:g} Hz does not "
                                 "run (its sections have no delay): put a transport delay in the plant set's delay_s, "
                                 "the computation's in `DesignSpecs::compute_delay_samples`",
                                 given->delay_s, o.specs.sample_rate_hz));
  CompensatorDesign r;
  if (baseline) {
    r.baseline = *baseline;
    r.baseline_evaluation = evaluate(*baseline, plants, o.specs, o.objective);
  }
  if (given) {
    r.design = *given;
    r.evaluation = evaluate(*given, plants, o.specs, o.objective);
  } else {
    SynthesisOptions so = o.synthesis;
    so.objective = o.objective;
    const auto s = synthesize(plants, o.specs, so, baseline);
    r.synthesized = true;
    r.design = s.design;
    r.evaluation = s.evaluation;
    r.evaluations = s.evaluations;
    r.on_bounds = s.on_bounds;
  }
  if (o.specs.sample_rate_hz > 0.0) {
    const double T = 1.0 / o.specs.sample_rate_hz;
    r.discrete = model::discretize(r.design, T, o.discretize);
    r.running = evaluate(*r.discrete, r.design.lead_lag_dc_gain(), plants, o.specs, o.objective);
    // A discrete form never makes the running loop worse than Tustin's plain map does.
    const bool plain_tustin = o.discretize.method == model::Discretization::kTustin && o.discretize.prewarp_rad_s == 0.0 &&
                              !o.discretize.auto_prewarp;
    if (!plain_tustin) {
      const model::DiscreteCompensator t = model::discretize(r.design, T, {});
      const Evaluation te = evaluate(t, r.design.lead_lag_dc_gain(), plants, o.specs, o.objective);
      const double excess = model::discretization_error(r.design, *r.discrete, 1e-3, std::numbers::pi / T).max_gain_excess_db;
      const double tustin_excess = model::discretization_error(r.design, t, 1e-3, std::numbers::pi / T).max_gain_excess_db;
      const std::string worse = worse_than(*r.running, te, excess, tustin_excess);
      if (!worse.empty()) {
        r.discretization_fallback =
            fmt::format("the {} map made {} (Tustin's map); Tustin's is used", model::to_string(r.discrete->method), worse);
        r.discrete = t;
        r.running = te;
      }
    }
    r.discretization_error = model::discretization_error(r.design, *r.discrete, 1e-3, 0.2 * std::numbers::pi / T);
    // Judged to Nyquist too: a map exact to a fifth of it may peak above (the fit's pole at
    // z = -0.9989 gave |C| 958 at Nyquist against the continuous 20).
    r.discretization_error_nyquist = model::discretization_error(r.design, *r.discrete, 1e-3, std::numbers::pi / T);
  }
  if (o.confidence) check_with_confidence(r, set, o, region);
  return r;
}

model::GainFileJoint gain_file_joint(const CompensatorDesign& d, const CompensatorDesignOptions& o,
                                     const RuntimeSettings& runtime, const std::string& joint_name,
                                     const std::string& plant_set) {
  if (!d.discrete || !d.running) throw UsageError("a gain file holds the loop as it runs: give the sample rate");
  model::GainFileJoint j;
  j.name = joint_name;
  j.sample_rate_hz = o.specs.sample_rate_hz;
  j.compensator = d.design;
  j.discrete = *d.discrete;
  j.output_limit_counts = runtime.output_limit_counts;
  j.integral_limit_counts = runtime.integral_limit_counts;
  j.integral_sign_change_factor = runtime.integral_sign_change_factor;
  j.compute_delay_samples = o.specs.compute_delay_samples;
  auto& rec = j.design;
  rec.plant_set = plant_set;
  rec.objective = d.synthesized ? to_string(o.objective) : "given";
  rec.stiffness_counts_per_rad = o.specs.stiffness_counts_per_rad;
  rec.gm_min_db = o.specs.gm_min_db;
  rec.pm_min_deg = o.specs.pm_min_deg;
  rec.theta_max_rad = o.specs.theta_max_rad;
  rec.drive_limit_counts = o.specs.drive_limit_counts;
  rec.discretization_max_gain_db = d.discretization_error.max_gain_db;
  rec.discretization_max_phase_deg = d.discretization_error.max_phase_deg;
  rec.discretization_nyquist_gain_excess_db = d.discretization_error_nyquist.max_gain_excess_db;
  rec.discretization_nyquist_phase_deg = d.discretization_error_nyquist.max_phase_deg;
  rec.plants = d.running->plants;
  return j;
}

void put_joint(model::GainFile& file, model::GainFileJoint joint) {
  for (auto& existing : file.joints)
    if (existing.name == joint.name) {
      existing = std::move(joint);
      return;
    }
  file.joints.push_back(std::move(joint));
}

}  // namespace loopsmith::design
