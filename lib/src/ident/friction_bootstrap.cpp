// fit-plant --friction --bootstrap: the friction fit's standard deviations from refits.
//
// The sampled model's cost is rough in every parameter (an event moving to another sample moves
// that sample's output by a whole jump: friction_fit.cpp), so its curvature at the minimum says
// little of where the minimum of another log of the same joint falls: on sixteen seeded logs of
// one joint d's estimates scatter 4 times as far as s^2 (J^T J)^-1 (scaled by the residuals'
// correlation time) says (tests/ident/friction_fit_test.cpp). What does say it is to do it: logs the rig
// would record of the fitted joint (ident::simulate_rig, sweep sim's rig: each log's command, the
// fit's plant, bias and friction, the position noise the residuals leave, read in the log's
// counts), each refitted by the chain that made the fit, their spread the deviations.
#include "ident/friction_bootstrap.hpp"

#include <algorithm>
#include <cmath>
#include <fmt/format.h>

#include "loopsmith/error.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"

namespace loopsmith::ident::friction_detail {

using model::PlantFit;
using model::Signals;

namespace {

double mean_of(const std::vector<double>& v) {
  double s = 0.0;
  for (const double x : v) s += x;
  return s / static_cast<double>(v.size());
}

double covariance_of(const std::vector<double>& a, const std::vector<double>& b) {
  const double ma = mean_of(a), mb = mean_of(b);
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += (a[i] - ma) * (b[i] - mb);
  return s / static_cast<double>(a.size() - 1);
}

double stddev_of(const std::vector<double>& v) { return std::sqrt(covariance_of(v, v)); }

}  // namespace

void bootstrap_friction(PlantFit& fit, const std::vector<Signals>& logs, int replicates, std::uint64_t seed,
                        const std::function<PlantFit(const std::vector<Signals>&)>& refit) {
  if (!fit.friction) throw UsageError("bootstrap_friction: the fit carries no friction to take the spread of");
  for (const Signals& l : logs)
    if (l.closed_loop())
      throw UsageError(fmt::format("{}: the bootstrap replays each log's command to the fitted joint open loop, and a "
                                   "closed-loop log's command depends on the joint (its column r): not with "
                                   "`PlantFitJob::friction_bootstrap`",
                                   l.source));
  const model::PlantFriction& friction = *fit.friction;
  RigOptions rig;
  rig.sample_rate_hz = 1.0 / logs[0].sample_time_s;
  rig.bias_counts = fit.bias_counts;
  rig.coulomb_deflection_rad = friction.coulomb_deflection_rad;
  rig.stiction_ratio = friction.stiction_ratio;
  // The position noise: what the noiseless rig leaves of each log (about its mean, the log's
  // y0), less the quantizer's share q^2 / 12 (Sheppard's correction: a sweep carries the joint
  // over many counts, so the rounding error is uniform and independent of the noise).
  std::vector<double> quanta;
  double excess = 0.0, samples = 0.0;
  for (const Signals& l : logs) {
    const double q = output_quantum(l.y);
    quanta.push_back(q);
    const std::vector<double> quiet = simulate_rig(fit.tf, l.u, rig).y;
    if (quiet.size() != l.y.size()) throw NumericalError("bootstrap_friction: the rig's log is not the log's length");
    double mean = 0.0;
    for (std::size_t k = 0; k < quiet.size(); ++k) mean += (l.y[k] - quiet[k]) / static_cast<double>(quiet.size());
    for (std::size_t k = 0; k < quiet.size(); ++k) excess += (l.y[k] - quiet[k] - mean) * (l.y[k] - quiet[k] - mean);
    excess -= static_cast<double>(quiet.size()) * q * q / 12.0;
    samples += static_cast<double>(quiet.size());
  }
  model::FitBootstrap b;
  b.noise_rad = std::sqrt(std::max(0.0, excess / samples));
  b.count_rad = *std::max_element(quanta.begin(), quanta.end());
  b.seed = seed;
  // The refits; a failed one is counted, not hidden.
  std::vector<PlantFit> fits;
  int failed = 0;
  for (int r = 0; r < replicates; ++r) {
    std::vector<Signals> replicate = logs;
    for (std::size_t l = 0; l < logs.size(); ++l) {
      RigOptions o = rig;
      o.noise_rad = b.noise_rad;
      o.resolver_count_rad = quanta[l];
      o.seed = seed + static_cast<std::uint64_t>(r) * logs.size() + l;
      replicate[l].y = simulate_rig(fit.tf, logs[l].u, o).y;
      replicate[l].source = fmt::format("{} (bootstrap replicate {})", logs[l].source, r + 1);
    }
    try {
      PlantFit g = refit(replicate);
      if (g.converged && g.friction && g.theta.size() == fit.theta.size()) {
        fits.push_back(std::move(g));
        continue;
      }
    } catch (const NumericalError&) {
    }
    ++failed;
  }
  if (10 * failed > replicates)
    throw NumericalError(fmt::format("the friction fit is not repeatable on logs like these: {} of {} refits of logs "
                                     "simulated from it failed, so its standard deviations cannot be taken from them",
                                     failed, replicates));
  b.replicates = static_cast<int>(fits.size());
  // The spread: theta's covariance, the rest's deviations, and the replicates' mean off the fit.
  const auto values = [&](auto get) {
    std::vector<double> v;
    for (const PlantFit& g : fits) v.push_back(get(g));
    return v;
  };
  const std::size_t p = fit.theta.size();
  std::vector<std::vector<double>> theta(p);
  for (std::size_t j = 0; j < p; ++j) theta[j] = values([j](const PlantFit& g) { return g.theta[j]; });
  fit.theta_stddev.assign(p, 0.0);
  fit.theta_covariance.assign(p * p, 0.0);
  for (std::size_t j = 0; j < p; ++j) {
    fit.theta_stddev[j] = stddev_of(theta[j]);
    for (std::size_t k = 0; k < p; ++k) fit.theta_covariance[j * p + k] = covariance_of(theta[j], theta[k]);
  }
  fit.bias_stddev = stddev_of(values([](const PlantFit& g) { return g.bias_counts; }));
  fit.y0_stddev = stddev_of(values([](const PlantFit& g) { return g.y0_rad; }));
  const auto spread = [&](double PlantFit::*field, double PlantFit::*sd, double* offset) {
    const auto v = values([field](const PlantFit& g) { return g.*field; });
    fit.*sd = stddev_of(v);
    *offset = mean_of(v) / (fit.*field) - 1.0;
  };
  spread(&PlantFit::velocity_gain, &PlantFit::velocity_gain_stddev, &b.velocity_gain_offset);
  if (std::isfinite(fit.wn_rad_s)) spread(&PlantFit::wn_rad_s, &PlantFit::wn_stddev, &b.wn_offset);
  if (std::isfinite(fit.zeta)) spread(&PlantFit::zeta, &PlantFit::zeta_stddev, &b.zeta_offset);
  model::PlantFriction& f = *fit.friction;
  b.coulomb_deflection_curvature_stddev = f.coulomb_deflection_stddev;
  b.stiction_ratio_curvature_stddev = f.stiction_ratio_stddev;
  const auto d = values([](const PlantFit& g) { return g.friction->coulomb_deflection_rad; });
  const auto ratio = values([](const PlantFit& g) { return g.friction->stiction_ratio; });
  f.coulomb_deflection_stddev = stddev_of(d);
  f.stiction_ratio_stddev = stddev_of(ratio);
  b.coulomb_deflection_offset = mean_of(d) / f.coulomb_deflection_rad - 1.0;
  b.stiction_ratio_offset = mean_of(ratio) / f.stiction_ratio - 1.0;
  fit.bootstrap = b;
}

}  // namespace loopsmith::ident::friction_detail
