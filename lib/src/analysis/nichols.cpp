#include "loopsmith/analysis/nichols.hpp"

#include "loopsmith/units.hpp"

#include <cmath>
#include <fmt/format.h>
#include <numbers>
#include "detail/parallel.hpp"

#include "loopsmith/error.hpp"
#include "loopsmith/lti/state_space.hpp"

namespace loopsmith::analysis {

NicholsPoint LoopShape::at(double w) const {
  const double y = zpk_.y_of(w);
  return {w, 20.0 * axis_.log_mag(y) / std::log(10.0), axis_.phase(y) * kDegPerRad};
}

LoopMaker::LoopMaker(const lti::TransferFunction* comp, const NicholsOptions& opt) {
  const bool sampled = opt.sample_rate_hz > 0.0;
  T_ = sampled ? 1.0 / opt.sample_rate_hz : 0.0;
  if (opt.discrete && !(comp && model::runs_at(*opt.discrete, opt.sample_rate_hz)))
    throw UsageError(fmt::format("`NicholsOptions::sample_rate_hz` {:g} Hz is not the rate of the sections the loop runs "
                                 "({:g} Hz)",
                                 opt.sample_rate_hz, 1.0 / opt.discrete->sample_time_s));
  model::require_delay(opt.loop_delay_s, "NicholsOptions::loop_delay_s");
  delay_s_ = opt.loop_delay_s;
  if (opt.discrete) comp_ = model::to_w_plane(*opt.discrete);
  else if (comp) comp_ = sampled ? lti::tustin(lti::zpk(*comp), T_) : lti::zpk(*comp);
}

lti::Zpk LoopMaker::operator()(const model::Plant& p) const {
  lti::Zpk loop = model::loop_plant(p, T_, delay_s_);
  return comp_ ? lti::series(*comp_, loop) : loop;
}

NicholsResult analyze_nichols(const std::vector<model::Plant>& plants, const lti::TransferFunction* comp,
                              const NicholsOptions& opt) {
  NicholsResult r;
  r.sample_rate_hz = opt.sample_rate_hz;
  r.has_compensator = comp != nullptr;
  if (comp) r.compensator_name = opt.compensator_name.empty() ? "compensator" : opt.compensator_name;
  const LoopMaker make_loop(comp, opt);
  std::vector<double> grid;
  if (opt.curves) {
    double w_max = opt.w_max_rad_s;
    if (opt.sample_rate_hz > 0.0) w_max = std::min(w_max, 0.999 * std::numbers::pi * opt.sample_rate_hz);
    grid = lti::log_grid(opt.w_min_rad_s, w_max, opt.points);
  }

  r.loops.resize(plants.size());
  auto work = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const model::Plant& p = plants[i];
      LoopResult& lr = r.loops[i];
      lr.name = p.name;
      const lti::Zpk loop = make_loop(p);
      lr.margins = lti::margins(loop);
      if (!lr.margins.verified)
        throw NumericalError(fmt::format("{}: the loop's figures disagree with their independent check: {}", p.name,
                                         lr.margins.disagreement));
      if (opt.curves) lr.shape = LoopShape(loop);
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
