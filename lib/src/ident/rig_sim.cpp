#include "loopsmith/ident/rig_sim.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>

#include "loopsmith/error.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/model/nonlinearity.hpp"
#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::ident {

using model::Excitation;
using model::RigLog;

RigLog simulate_rig(const lti::TransferFunction& plant, const std::vector<double>& e, const RigOptions& o) {
  if (!(o.sample_rate_hz > 0.0 && std::isfinite(o.sample_rate_hz)))
    throw UsageError(fmt::format("`RigOptions::sample_rate_hz` {} must be a positive number of Hz", o.sample_rate_hz));
  if (!plant.is_strictly_proper()) throw UsageError("the rig's plant must be strictly proper");
  if (!(o.deadzone_counts >= 0.0) || !(o.resolver_count_rad >= 0.0) || !(o.noise_rad >= 0.0) ||
      !(o.kp_counts_per_rad >= 0.0) || !std::isfinite(o.bias_counts) || !std::isfinite(o.deadzone_counts) ||
      !std::isfinite(o.resolver_count_rad) || !std::isfinite(o.noise_rad) || !std::isfinite(o.kp_counts_per_rad))
    throw UsageError("deadzone, resolver quantum, noise and kp must be finite and not negative; bias finite");
  const bool friction = o.coulomb_deflection_rad > 0.0;
  if (!(o.coulomb_deflection_rad >= 0.0 && std::isfinite(o.coulomb_deflection_rad)))
    throw UsageError(fmt::format("`RigOptions::coulomb_deflection_rad` {} must be a finite angle >= 0 (0: no friction)",
                                 o.coulomb_deflection_rad));
  if (!(o.stiction_ratio >= 1.0 && std::isfinite(o.stiction_ratio)))
    throw UsageError(fmt::format("`RigOptions::stiction_ratio` {} must be at least 1 (1: backlash)", o.stiction_ratio));
  if (friction && o.input_delay_s > 0.0)
    throw UsageError("`RigOptions::coulomb_deflection_rad` with an input delay: the friction's path is not simulated "
                     "through the delay's states");
  const double T = 1.0 / o.sample_rate_hz;
  model::require_delay(o.input_delay_s, "RigOptions::input_delay_s");
  model::delay_samples(o.input_delay_s, T, "the rig's plant");
  // With friction the plant moves in substeps (the actuator's path between samples).
  const int sub = friction ? kFrictionSubsteps : 1;
  const auto d = lti::zoh_state_space(plant, T / sub, o.input_delay_s);
  const auto n = static_cast<int>(d.Phi.rows());
  const auto element = friction ? model::make_stick_slip(o.coulomb_deflection_rad, o.stiction_ratio) : nullptr;
  model::ElementState joint{0.0, 0.0, 0};  // at rest, centred in its play
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), next(n);
  std::mt19937_64 gen(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const bool closed = o.kp_counts_per_rad > 0.0;

  RigLog log;
  const std::size_t N = e.size();
  log.t.resize(N);
  log.u.resize(N);
  log.y.resize(N);
  if (closed) log.r = e;
  double x_prev = 0.0, x_last = 0.0;  // the actuator at the last two substeps (its turning points)
  for (std::size_t k = 0; k < N; ++k) {
    const double y = friction ? joint.y : d.C.dot(x);
    double ym = y + (o.noise_rad > 0.0 ? o.noise_rad * noise(gen) : 0.0);
    if (o.resolver_count_rad > 0.0) ym = o.resolver_count_rad * std::round(ym / o.resolver_count_rad);
    const double cmd = closed ? o.kp_counts_per_rad * (e[k] - ym) : e[k];
    const double u = runtime::dac_output(cmd);
    const double v = deadzone(u + o.bias_counts, o.deadzone_counts);
    for (int j = 0; j < sub; ++j) {
      next.noalias() = d.Phi * x;
      next += d.Gamma * v;
      x.swap(next);
      if (!friction) continue;
      // The element moves monotonically between turning points: at one (the path reversed at the
      // last substep), first to the parabola's extremum through the three substeps around it.
      // (Stepping to the extremum now, after the element went to x1, is right either side of
      // x1: the moves x0 -> x1 -> peak and x0 -> peak are the same monotone move.)
      const double x2 = d.C.dot(x), x1 = x_last;
      if ((x1 - x_prev) * (x2 - x1) < 0.0) {
        const double den = x_prev - 2.0 * x1 + x2;  // the parabola through (-1, x0), (0, x1), (1, x2)
        const double peak = den != 0.0 ? x1 - 0.125 * (x2 - x_prev) * (x2 - x_prev) / den : x1;
        if ((peak - x1) * (x1 - x_prev) > 0.0) joint = element->step(joint, peak);
      }
      joint = element->step(joint, x2);
      x_prev = x1;
      x_last = x2;
    }
    log.t[k] = static_cast<double>(k) * T;
    log.u[k] = u;
    log.y[k] = ym;
  }
  return log;
}

}  // namespace loopsmith::ident
