#include "loopsmith/analysis/nichols.hpp"

#include "loopsmith/units.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include "detail/parallel.hpp"

#include "loopsmith/lti/discretize.hpp"

namespace loopsmith::analysis {

namespace {
}

LoopShape::LoopShape(const lti::Polynomial& num, const lti::Polynomial& den, double T)
    : num_(num), den_(den), T_(T) {
  // Factor as K lambda^(nz - np) prod (1 - lambda/z) / prod (1 - lambda/p): each factor's angle
  // is 0 at w = 0, so the phase starts at the textbook value (-90 deg per net integrator, -180
  // more for a negative low-frequency gain) and stays continuous in w.
  const int nz0 = num.roots_at_origin();
  const int np0 = den.roots_at_origin();
  for (const auto& z : num.roots())
    if (z != 0.0) zeros_.push_back(z);
  for (const auto& p : den.roots())
    if (p != 0.0) poles_.push_back(p);
  const double k_low = num[nz0] / den[np0];
  sign_phase_deg_ = 90.0 * (nz0 - np0) + (k_low < 0.0 ? -180.0 : 0.0);
}

NicholsPoint LoopShape::at(double w) const {
  const double y = T_ > 0.0 ? std::tan(0.5 * w * T_) : w;
  const std::complex<double> lam(0.0, y);
  double phase = sign_phase_deg_;
  for (const auto& z : zeros_) phase += std::arg(1.0 - lam / z) * kDegPerRad;
  for (const auto& p : poles_) phase -= std::arg(1.0 - lam / p) * kDegPerRad;
  const double gain = 20.0 * std::log10(std::abs(num_(lam) / den_(lam)));
  return {w, gain, phase};
}

NicholsResult analyze_nichols(const std::vector<model::Plant>& plants, const lti::TransferFunction* comp,
                              const NicholsOptions& opt) {
  NicholsResult r;
  r.sample_rate_hz = opt.sample_rate_hz;
  r.has_compensator = comp != nullptr;
  const bool sampled = opt.sample_rate_hz > 0.0;
  const double T = sampled ? 1.0 / opt.sample_rate_hz : 0.0;
  std::vector<double> grid;
  if (opt.curves) {
    double w_max = opt.w_max_rad_s;
    if (sampled) w_max = std::min(w_max, 0.999 * std::numbers::pi / T);
    grid = lti::log_grid(opt.w_min_rad_s, w_max, opt.points);
  }
  std::optional<lti::WPlaneTransferFunction> comp_w;
  if (sampled && comp) comp_w = lti::tustin_w_plane(*comp, T);

  r.loops.resize(plants.size());
  auto work = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const model::Plant& p = plants[i];
      LoopResult& lr = r.loops[i];
      lr.name = p.name;
      if (sampled) {
        lti::WPlaneTransferFunction loop = lti::zoh_w_plane(p.tf, T);
        if (comp_w) loop = lti::series(*comp_w, loop);
        lr.margins = lti::margins(loop);
        if (opt.curves) lr.shape = LoopShape(loop.num(), loop.den(), T);
      } else {
        const lti::TransferFunction loop = comp ? lti::series(*comp, p.tf) : p.tf;
        lr.margins = lti::margins(loop);
        if (opt.curves) lr.shape = LoopShape(loop.num(), loop.den(), 0.0);
      }
      if (opt.curves) {
        lr.curve.reserve(grid.size());
        for (double w : grid) lr.curve.push_back(lr.shape.at(w));
      }
    }
  };
  detail::parallel_for(plants.size(), work);  // every loop is independent
  return r;
}

std::vector<std::string> check_requirements(const NicholsResult& result, const Requirements& req) {
  std::vector<std::string> fails;
  for (const LoopResult& l : result.loops) {
    const lti::Margins& m = l.margins;
    if (!m.closed_loop_stable && (req.gm_db || req.pm_deg || req.ms_db)) {
      fails.push_back(fmt::format("{}: closed loop is unstable", l.name));
      continue;
    }
    if (req.gm_db && !(m.gain_margin_db >= *req.gm_db))
      fails.push_back(fmt::format("{}: gain margin {:.3f} dB < required {:g} dB", l.name, m.gain_margin_db, *req.gm_db));
    if (req.pm_deg && !(m.phase_margin_deg >= *req.pm_deg))
      fails.push_back(
          fmt::format("{}: phase margin {:.3f} deg < required {:g} deg", l.name, m.phase_margin_deg, *req.pm_deg));
    if (req.ms_db && !(m.ms_db <= *req.ms_db))
      fails.push_back(fmt::format("{}: peak sensitivity {:.3f} dB > allowed {:g} dB", l.name, m.ms_db, *req.ms_db));
  }
  return fails;
}

}  // namespace loopsmith::analysis
