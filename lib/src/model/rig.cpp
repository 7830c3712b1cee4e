#include "loopsmith/model/rig.hpp"

#include <cmath>
#include <fmt/format.h>
#include <random>

#include "loopsmith/error.hpp"
#include "loopsmith/runtime/hardware.hpp"

namespace loopsmith::model {

void RigInstruments::validate() const {
  if (!(sample_rate_hz > 0.0 && std::isfinite(sample_rate_hz)))
    throw UsageError(fmt::format("`RigOptions::sample_rate_hz` {} must be a positive number of Hz", sample_rate_hz));
  if (!(deadzone_counts >= 0.0) || !(resolver_count_rad >= 0.0) || !(noise_rad >= 0.0) || !(kp_counts_per_rad >= 0.0) ||
      !std::isfinite(bias_counts) || !std::isfinite(deadzone_counts) || !std::isfinite(resolver_count_rad) ||
      !std::isfinite(noise_rad) || !std::isfinite(kp_counts_per_rad))
    throw UsageError("deadzone, resolver quantum, noise and kp must be finite and not negative; bias finite");
}

RigLog run_rig(RigJoint& joint, const std::vector<double>& e, const RigInstruments& o) {
  o.validate();
  const double T = 1.0 / o.sample_rate_hz;
  std::mt19937_64 gen(o.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const bool closed = o.kp_counts_per_rad > 0.0;
  RigLog log;
  const std::size_t N = e.size();
  log.t.resize(N);
  log.u.resize(N);
  log.y.resize(N);
  if (closed) log.r = e;
  for (std::size_t k = 0; k < N; ++k) {
    double ym = joint.position() + (o.noise_rad > 0.0 ? o.noise_rad * noise(gen) : 0.0);
    if (o.resolver_count_rad > 0.0) ym = o.resolver_count_rad * std::round(ym / o.resolver_count_rad);
    const double cmd = closed ? o.kp_counts_per_rad * (e[k] - ym) : e[k];
    const double u = runtime::dac_output(cmd);
    joint.hold(deadzone(u + o.bias_counts, o.deadzone_counts));
    log.t[k] = static_cast<double>(k) * T;
    log.u[k] = u;
    log.y[k] = ym;
  }
  return log;
}

}  // namespace loopsmith::model
