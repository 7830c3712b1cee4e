#include "loopsmith/analysis/drive.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include "detail/parallel.hpp"

#include "loopsmith/error.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/lti/margins.hpp"

namespace loopsmith::analysis {

void DriveOptions::validate() const {
  if (!(theta_max_rad > 0.0 && std::isfinite(theta_max_rad)))
    throw UsageError(fmt::format("`DriveOptions::theta_max_rad` {} must be a positive angle", theta_max_rad));
  if (!(limit_counts > 0.0 && std::isfinite(limit_counts)))
    throw UsageError(fmt::format("`DriveOptions::limit_counts` {} must be a positive number of counts", limit_counts));
  if (!(sample_rate_hz >= 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`DriveOptions::sample_rate_hz` {} must be a positive number of Hz", sample_rate_hz));
  if (!(w_min_rad_s > 0.0 && w_max_rad_s > w_min_rad_s && std::isfinite(w_max_rad_s)))
    throw UsageError("`DriveOptions::w_min_rad_s` and `DriveOptions::w_max_rad_s` must satisfy 0 < min < max");
  if (points < 2 || points > 1000000) throw UsageError("`DriveOptions::points` must be between 2 and 1000000");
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

namespace {

// Gc/(1 + Gc P) = Nc Dp / (Dc Dp + Nc Np), in s (T = 0) or in the w-plane variable v.
DrivePeak peak_of(const lti::Polynomial& nc, const lti::Polynomial& dc, const lti::Polynomial& np,
                  const lti::Polynomial& dp, double T, const DriveOptions& opt) {
  const bool sampled = T > 0.0;
  const lti::Polynomial top = dc * dp + nc * np;  // the closed-loop characteristic polynomial
  const lti::Polynomial bottom = nc * dp;
  DrivePeak r;
  const int n = std::max(top.degree(), bottom.degree());
  r.closed_loop_stable = top.degree() == n && lti::is_hurwitz(top);
  const auto m = lti::min_ratio_on_axis(top, bottom, {});
  const double peak_gain = m.value > 0.0 ? 1.0 / m.value : lti::Margins::kInf;
  r.peak_counts = peak_gain * opt.theta_max_rad;
  r.peak_db = 20.0 * std::log10(r.peak_counts);
  r.w_peak_rad_s = m.at_infinity ? (sampled ? std::numbers::pi / T : lti::Margins::kInf)
                                 : (sampled ? 2.0 / T * std::atan(m.y) : m.y);
  r.margin_db = 20.0 * std::log10(opt.limit_counts) - r.peak_db;
  r.pass = r.closed_loop_stable && r.peak_counts <= opt.limit_counts;
  if (opt.curves) {
    double w_max = opt.w_max_rad_s;
    if (sampled) w_max = std::min(w_max, 0.999 * std::numbers::pi / T);
    r.w_rad_s = lti::log_grid(opt.w_min_rad_s, w_max, opt.points);
    for (double w : r.w_rad_s) {
      const std::complex<double> lam(0.0, sampled ? std::tan(0.5 * w * T) : w);
      r.counts_db.push_back(20.0 * std::log10(std::abs(bottom(lam) / top(lam)) * opt.theta_max_rad));
    }
  }
  return r;
}

}  // namespace

DrivePeak drive_peak(const lti::TransferFunction& comp, const lti::TransferFunction& plant, const DriveOptions& opt) {
  if (opt.sample_rate_hz > 0.0) return drive_peak(lti::tustin_w_plane(comp, 1.0 / opt.sample_rate_hz), plant, opt);
  return peak_of(comp.num(), comp.den(), plant.num(), plant.den(), 0.0, opt);
}

DrivePeak drive_peak(const lti::WPlaneTransferFunction& comp, const lti::TransferFunction& plant, const DriveOptions& opt) {
  const double T = comp.sample_time();
  const auto pw = lti::zoh_w_plane(plant, T);
  return peak_of(comp.num(), comp.den(), pw.num(), pw.den(), T, opt);
}

DriveResult analyze_drive(const std::vector<model::Plant>& plants, const lti::TransferFunction& comp,
                          const DriveOptions& opt) {
  opt.validate();
  DriveResult r;
  r.options = opt;
  r.plants.resize(plants.size());
  auto work = [&](std::size_t b, std::size_t e) {
    for (std::size_t i = b; i < e; ++i) {
      r.plants[i] = drive_peak(comp, plants[i].tf, opt);
      r.plants[i].name = plants[i].name;
    }
  };
  detail::parallel_for(plants.size(), work);  // every loop is independent
  return r;
}

}  // namespace loopsmith::analysis
