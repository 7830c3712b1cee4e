#include "loopsmith/ident/rig_sim.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>
#include <random>

#include "loopsmith/error.hpp"
#include "loopsmith/lti/discretize.hpp"
#include "loopsmith/model/plant.hpp"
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
  const double T = 1.0 / o.sample_rate_hz;
  model::require_delay(o.input_delay_s, "RigOptions::input_delay_s");
  model::delay_samples(o.input_delay_s, T, "the rig's plant");
  const auto d = lti::zoh_state_space(plant, T, o.input_delay_s);
  const auto n = static_cast<int>(d.Phi.rows());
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
  for (std::size_t k = 0; k < N; ++k) {
    const double y = d.C.dot(x);
    double ym = y + (o.noise_rad > 0.0 ? o.noise_rad * noise(gen) : 0.0);
    if (o.resolver_count_rad > 0.0) ym = o.resolver_count_rad * std::round(ym / o.resolver_count_rad);
    const double cmd = closed ? o.kp_counts_per_rad * (e[k] - ym) : e[k];
    const double u = runtime::dac_output(cmd);
    const double v = deadzone(u + o.bias_counts, o.deadzone_counts);
    next.noalias() = d.Phi * x;
    next += d.Gamma * v;
    x.swap(next);
    log.t[k] = static_cast<double>(k) * T;
    log.u[k] = u;
    log.y[k] = ym;
  }
  return log;
}

}  // namespace loopsmith::ident
