#include "loopsmith/analysis/drive.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include "detail/parallel.hpp"

#include "loopsmith/error.hpp"
#include "loopsmith/lti/axis_search.hpp"
#include "loopsmith/lti/state_space.hpp"
#include "loopsmith/lti/margins.hpp"

namespace loopsmith::analysis {

void DriveOptions::validate() const {
  if (!(theta_max_rad > 0.0 && std::isfinite(theta_max_rad)))
    throw UsageError(fmt::format("`DriveOptions::theta_max_rad` {} must be a positive angle", theta_max_rad));
  if (!(counts_per_unit > 0.0 && std::isfinite(counts_per_unit)))
    throw UsageError(fmt::format("`DriveOptions::counts_per_unit` {} must be positive", counts_per_unit));
  if (!(limit_counts > 0.0 && std::isfinite(limit_counts)))
    throw UsageError(fmt::format("`DriveOptions::limit_counts` {} must be a positive number of counts", limit_counts));
  if (!(sample_rate_hz >= 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`DriveOptions::sample_rate_hz` {} must be a positive number of Hz", sample_rate_hz));
  if (!(w_min_rad_s > 0.0 && w_max_rad_s > w_min_rad_s && std::isfinite(w_max_rad_s)))
    throw UsageError("`DriveOptions::w_min_rad_s` and `DriveOptions::w_max_rad_s` must satisfy 0 < min < max");
  if (points < 2 || points > 1000000) throw UsageError("`DriveOptions::points` must be between 2 and 1000000");
  model::require_delay(loop_delay_s, "DriveOptions::loop_delay_s");
  if (discrete && !model::runs_at(*discrete, sample_rate_hz))
    throw UsageError(fmt::format("`DriveOptions::sample_rate_hz` {:g} Hz is not the rate of the sections the loop runs "
                                 "({:g} Hz)",
                                 sample_rate_hz, 1.0 / discrete->sample_time_s));
}

std::vector<std::string> check_drive(const DriveResult& r) {
  std::vector<std::string> fails;
  for (const auto& p : r.plants)
    if (!p.pass)
      fails.push_back(p.closed_loop_stable ? fmt::format("{}: drive peak {:.1f} counts > limit {:g} counts at {:.4g} rad/s",
                                                         p.name, p.peak_counts, r.options.limit_counts, p.w_peak_rad_s)
                                           : fmt::format("{}: closed loop is unstable", p.name));
  return fails;
}

bool DriveResult::all_pass() const {
  for (const auto& p : plants)
    if (!p.pass) return false;
  return true;
}

DrivePeak drive_peak(const lti::Zpk& comp, const lti::Zpk& plant, const DriveOptions& opt) {
  const lti::Zpk L = lti::series(comp, plant);
  const lti::AxisLoop AL(L), AW(comp);
  DrivePeak r;
  const auto st = lti::closed_loop_stability(L);
  r.closed_loop_stable = st.stable;
  if (!st.verified) r.verified = false, r.disagreement = st.disagreement;
  const lti::AxisMinimum m = lti::return_difference_minimum(L, &comp);
  const double peak_gain = m.value > 0.0 ? 1.0 / m.value : lti::Margins::kInf;
  const double scale = opt.theta_max_rad * opt.counts_per_unit;  // rad of reference to DAC counts
  r.peak_counts = peak_gain * scale;
  r.peak_db = 20.0 * std::log10(r.peak_counts);
  r.w_peak_rad_s = m.at_infinity ? L.w_end() : L.w_of(m.y);
  r.margin_db = 20.0 * std::log10(opt.limit_counts) - r.peak_db;
  r.pass = r.closed_loop_stable && r.peak_counts <= opt.limit_counts;
  // The check: no point of a plain grid above the peak.
  const double y0 = 1e-3 * AL.min_root_modulus(), y1 = 1e3 * AL.max_root_modulus();
  const double grid = opt.verify ? lti::grid_min_return_difference(AL, &AW, y0, y1, 400) : m.value;
  if (!m.complete || grid < m.value * (1.0 - 1e-9)) {
    r.verified = false;
    r.disagreement += (r.disagreement.empty() ? "" : "; ") +
                      fmt::format("the drive peak: a grid finds {:.9g} counts, above the exact {:.9g}",
                                  scale / grid, r.peak_counts);
  }
  if (opt.curves) {
    double w_max = opt.w_max_rad_s;
    if (L.sampled()) w_max = std::min(w_max, 0.999 * L.w_end());
    r.w_rad_s = lti::log_grid(opt.w_min_rad_s, w_max, opt.points);
    for (double w : r.w_rad_s) {
      const double y = L.y_of(w);
      r.counts_db.push_back(20.0 * std::log10(std::exp(AW.log_mag(y)) / std::abs(1.0 + AL.value(y)) * scale));
    }
  }
  return r;
}

DrivePeak drive_peak(const lti::TransferFunction& comp, const model::Plant& plant, const DriveOptions& opt) {
  if (opt.sample_rate_hz > 0.0) {
    const double T = 1.0 / opt.sample_rate_hz;
    const lti::Zpk c = opt.discrete ? model::to_w_plane(*opt.discrete) : lti::tustin(lti::zpk(comp), T);
    return drive_peak(c, model::loop_plant(plant, T, opt.loop_delay_s), opt);
  }
  return drive_peak(lti::zpk(comp), model::loop_plant(plant, 0.0, opt.loop_delay_s), opt);
}

DrivePeak drive_peak(const lti::TransferFunction& comp, const lti::TransferFunction& plant, const DriveOptions& opt) {
  model::Plant p;
  p.tf = plant;
  return drive_peak(comp, p, opt);
}

DriveResult analyze_drive(const std::vector<model::Plant>& plants, const lti::TransferFunction& comp,
                          const DriveOptions& opt) {
  opt.validate();
  DriveResult r;
  r.options = opt;
  r.plants.resize(plants.size());
  auto work = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      r.plants[i] = drive_peak(comp, plants[i], opt);
      r.plants[i].name = plants[i].name;
      if (!r.plants[i].verified)
        throw NumericalError(fmt::format("{}: the drive figures disagree with their independent check: {}",
                                         plants[i].name, r.plants[i].disagreement));
    }
  };
  detail::parallel_for(plants.size(), work);  // every loop is independent
  return r;
}

}  // namespace loopsmith::analysis
