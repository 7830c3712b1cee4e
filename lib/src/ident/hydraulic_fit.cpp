#include "loopsmith/ident/hydraulic_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <fmt/format.h>
#include <limits>
#include <memory>

#include "detail/parallel.hpp"
#include "ident/fit_support.hpp"
#include "loopsmith/error.hpp"

namespace loopsmith::ident {

using model::HydraulicEstimate;
using model::HydraulicJointParams;
using model::PlantFit;
using model::Signals;
using namespace fit_support;

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace

HydraulicJointParams joint_of(const HydraulicEstimate& e, double stick_velocity) {
  // J = D = 1, c = 1 / k (V_t = 4, beta = k), then g = K_v sqrt(P_s) k, lambda = C_l k.
  const double damping = 2.0 * e.zeta * e.wn_rad_s;
  const double lambda = e.leakage_share * damping, beta = damping - lambda;
  const double k = e.wn_rad_s * e.wn_rad_s - lambda * beta;
  const double g = e.velocity_gain * e.wn_rad_s * e.wn_rad_s;
  HydraulicJointParams p;
  p.supply_pressure_pa = e.supply_acceleration;
  p.displacement_m3_rad = 1.0;
  p.inertia = 1.0;
  p.volume_m3 = 4.0;
  p.bulk_modulus_pa = k;
  p.valve_gain = g / (k * std::sqrt(e.supply_acceleration));
  p.leakage = lambda / k;
  p.viscous = beta;
  p.coulomb_nm = e.coulomb_acceleration;
  p.stiction_nm = e.stiction_acceleration;
  p.stick_velocity = stick_velocity;
  return p;
}

HydraulicEstimate estimate_of(const HydraulicJointParams& p) {
  const double D = p.displacement_m3_rad, J = p.inertia, c = p.volume_m3 / (4.0 * p.bulk_modulus_pa);
  const double g = D * p.valve_gain * std::sqrt(p.supply_pressure_pa) / (c * J), k = D * D / (c * J);
  const double lambda = p.leakage / c, beta = p.viscous / J;
  HydraulicEstimate e;
  const double wn2 = k + lambda * beta;
  e.velocity_gain = g / wn2;
  e.wn_rad_s = std::sqrt(wn2);
  e.zeta = (lambda + beta) / (2.0 * e.wn_rad_s);
  e.leakage_share = lambda / (lambda + beta);
  e.supply_acceleration = D * p.supply_pressure_pa / J;
  e.coulomb_acceleration = p.coulomb_nm / J;
  e.stiction_acceleration = p.stiction_nm / J;
  return e;
}

std::vector<double> hydraulic_response(const HydraulicJointParams& p, const std::vector<double>& u, double bias,
                                       double y0, double T, int substeps) {
  model::HydraulicJoint joint(p, T / substeps, true);
  std::vector<double> y(u.size());
  for (std::size_t k = 0; k < u.size(); ++k) {
    y[k] = y0 + joint.state().theta;
    joint.step(u[k] + bias, T);
  }
  return y;
}

namespace {

// The residuals' sum of squares about each log's own least-squares line in the sample index.
double detrended_sse(const std::vector<const Signals*>& logs, const std::vector<double>& e) {
  std::size_t row = 0;
  double v = 0.0;
  for (const Signals* l : logs) {
    const std::size_t n = l->y.size();
    const double* x = e.data() + row;
    const double mid = 0.5 * static_cast<double>(n - 1);
    double mean = 0.0, sxy = 0.0, sxx = 0.0;
    for (std::size_t k = 0; k < n; ++k) mean += x[k];
    mean /= static_cast<double>(n);
    for (std::size_t k = 0; k < n; ++k) {
      const double t = static_cast<double>(k) - mid;
      sxy += t * (x[k] - mean);
      sxx += t * t;
    }
    const double slope = sxx > 0.0 ? sxy / sxx : 0.0;
    for (std::size_t k = 0; k < n; ++k) {
      const double d = x[k] - mean - slope * (static_cast<double>(k) - mid);
      v += d * d;
    }
    row += n;
  }
  return v;
}

// q: [ln K, ln wn, ln zeta, sigma, kappa = a_ref / A_s, ln (f_c / a_ref), ln (f_s / f_c), bias, y0...]
enum : int { kLnK, kLnWn, kLnZeta, kShare, kKappa, kLnFc, kLnRatio, kBias, kY0 };
constexpr int kNumeric = kBias + 1;  // the columns by differences (the y0s' are -1)

// A joint whose friction a log cannot tell from none (a millionth of the acceleration scale).
constexpr double kNoFriction = 1e-6;

class HydraulicOutputError final : public ceres::CostFunction {
 public:
  HydraulicOutputError(const std::vector<const Signals*>& logs, double a_ref)
      : logs_(logs), a_ref_(a_ref), P_(kY0 + static_cast<int>(logs.size())) {
    int n = 0;
    for (const Signals* l : logs) n += static_cast<int>(l->y.size());
    set_num_residuals(n);
    mutable_parameter_block_sizes()->push_back(P_);
  }
  int parameters() const { return P_; }
  /// Columns a solve holds (its manifold's): not differenced, left 0.
  void hold(std::vector<int> held) { held_ = std::move(held); }
  int rows() const { return num_residuals(); }

  HydraulicEstimate estimate(const double* q) const {
    HydraulicEstimate e;
    e.velocity_gain = std::exp(q[kLnK]);
    e.wn_rad_s = std::exp(q[kLnWn]);
    e.zeta = std::exp(q[kLnZeta]);
    e.leakage_share = q[kShare];
    e.supply_acceleration = q[kKappa] > 0.0 ? a_ref_ / q[kKappa] : 1e300;
    e.coulomb_acceleration = a_ref_ * std::exp(q[kLnFc]);
    e.stiction_acceleration = e.coulomb_acceleration * std::exp(std::max(q[kLnRatio], 0.0));
    return e;
  }

  /// residuals = y - model; false where the joint is not one (k <= 0) or the response not finite.
  bool residuals(const double* q, double* r) const {
    const HydraulicEstimate e = estimate(q);
    const double damping = 2.0 * e.zeta * e.wn_rad_s;
    const double lambda = e.leakage_share * damping;
    if (!(e.wn_rad_s * e.wn_rad_s - lambda * (damping - lambda) > 0.0)) return false;
    const HydraulicJointParams p = joint_of(e);
    std::size_t row = 0;
    for (std::size_t l = 0; l < logs_.size(); ++l) {
      const Signals& s = *logs_[l];
      const auto y = hydraulic_response(p, s.u, q[kBias], q[kY0 + static_cast<int>(l)], s.sample_time_s,
                                        kHydraulicFitSubsteps);
      for (std::size_t k = 0; k < y.size(); ++k) {
        r[row + k] = s.y[k] - y[k];
        if (!std::isfinite(r[row + k])) return false;
      }
      row += y.size();
    }
    return true;
  }

  bool Evaluate(double const* const* params, double* r, double** jacobians) const override {
    const double* q = params[0];
    if (!residuals(q, r)) return false;
    if (!jacobians || !jacobians[0]) return true;
    double* J = jacobians[0];
    const int n = rows();
    // Forward differences of whole responses, one column a task; the steps are large beside the
    // rounding and small beside the parameters' scale (the Karnopp band's sticking decisions make
    // the response move in tiny steps that a smaller step would see).
    bool ok = true;
    analysis::detail::parallel_for(static_cast<std::size_t>(kNumeric), [&](std::size_t begin, std::size_t end) {
      std::vector<double> shifted(q, q + P_), rj(static_cast<std::size_t>(n));
      for (std::size_t j = begin; j < end; ++j) {
        const int c = static_cast<int>(j);
        if (std::find(held_.begin(), held_.end(), c) != held_.end()) {
          for (int i = 0; i < n; ++i) J[i * P_ + c] = 0.0;
          continue;
        }
        const double h = c == kBias ? 1e-3 : 1e-4;
        // Forward, or backward where the forward side leaves the joints (k <= 0).
        shifted[j] = q[j] + h;
        double sign = 1.0;
        if (!residuals(shifted.data(), rj.data())) {
          shifted[j] = q[j] - h;
          sign = -1.0;
          if (!residuals(shifted.data(), rj.data())) {
            ok = false;
            return;
          }
        }
        for (int i = 0; i < n; ++i) J[i * P_ + c] = sign * (rj[static_cast<std::size_t>(i)] - r[i]) / h;
        shifted[j] = q[j];
      }
    }, 2);
    if (!ok) return false;
    std::size_t row = 0;
    for (std::size_t l = 0; l < logs_.size(); ++l) {
      for (std::size_t k = 0; k < logs_[l]->y.size(); ++k)
        for (int c = kY0; c < P_; ++c) J[(row + k) * static_cast<std::size_t>(P_) + static_cast<std::size_t>(c)] =
            c == kY0 + static_cast<int>(l) ? -1.0 : 0.0;
      row += logs_[l]->y.size();
    }
    return true;
  }

 private:
  std::vector<const Signals*> logs_;
  double a_ref_;
  int P_;
  std::vector<int> held_;
};

}  // namespace

PlantFit fit_hydraulic_joint(const std::vector<const Signals*>& logs, const PlantFit& start, const FitOptions& o) {
  if (logs.empty()) throw UsageError("the hydraulic fit needs a log");
  const ModelStructure& m = o.structure;
  if (m.zeros != 0 || m.poles != 2 || m.integrators != 1)
    throw UsageError("the hydraulic joint's linearization is K / (a s^3 + b s^2 + s): not with another structure");
  if (o.deadzone || o.friction)
    throw UsageError("the hydraulic joint carries its own friction and valve: not with a deadzone or stick-slip friction");
  for (const Signals* l : logs)
    if (std::abs(l->sample_time_s - logs.front()->sample_time_s) > 1e-9 * logs.front()->sample_time_s)
      throw UsageError(fmt::format("`{}` is sampled otherwise than `{}`: the logs of one fit share a rate", l->source,
                                   logs.front()->source));
  if (!(start.velocity_gain > 0.0 && start.wn_rad_s > 0.0 && start.zeta > 0.0 && start.zeta < 1.0))
    throw NumericalError(fmt::format("the linear fit the hydraulic fit starts from has no damped resonance (K {:.6g}, "
                                     "wn {:.6g}, zeta {:.6g})",
                                     start.velocity_gain, start.wn_rad_s, start.zeta));
  double u_max = 0.0;
  for (const Signals* l : logs)
    for (const double u : l->u) u_max = std::max(u_max, std::abs(u));
  // The acceleration scale: what the largest command gives at the resonance, K wn |u|.
  const double a_ref = start.velocity_gain * start.wn_rad_s * std::max(u_max, 1.0);
  const auto owner = std::make_unique<HydraulicOutputError>(logs, a_ref);
  HydraulicOutputError* cost = owner.get();
  const int P = cost->parameters();
  std::vector<double> q(static_cast<std::size_t>(P), 0.0);
  q[kLnK] = std::log(start.velocity_gain);
  q[kLnWn] = std::log(start.wn_rad_s);
  q[kLnZeta] = std::log(start.zeta);
  q[kShare] = 0.5;
  q[kKappa] = 0.0;
  q[kLnFc] = std::log(kNoFriction);
  q[kLnRatio] = 0.0;
  q[kBias] = std::isfinite(start.bias_counts) ? start.bias_counts : 0.0;  // (a frequency-domain start has none)
  for (std::size_t l = 0; l < logs.size(); ++l) q[static_cast<std::size_t>(kY0) + l] = logs[l]->y.front();

  std::vector<double> r(static_cast<std::size_t>(cost->rows()));
  // The sum of squares with each log's y0 moved to the mean of its residuals (x's y0s with it).
  const auto centred_sse = [&](std::vector<double>& x, std::vector<double>& e) {
    return cost->residuals(x.data(), e.data()) ? centre_logs(logs, e, x.data() + kY0, 1.0) : kInf;
  };

  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Solver::Options so = solver_options(o.max_iterations);
  so.function_tolerance = 1e-8;
  so.max_num_iterations = std::min(o.max_iterations, 100);
  ceres::Solver::Summary summary;
  const auto solve = [&](std::vector<double>& x, std::vector<int> held) {
    ceres::Problem problem(po);
    problem.AddResidualBlock(cost, nullptr, x.data());
    problem.SetParameterLowerBound(x.data(), kShare, 0.0);
    problem.SetParameterUpperBound(x.data(), kShare, 1.0);
    problem.SetParameterLowerBound(x.data(), kKappa, 0.0);
    problem.SetParameterLowerBound(x.data(), kLnRatio, 0.0);
    problem.SetParameterLowerBound(x.data(), kLnFc, std::log(kNoFriction));
    std::sort(held.begin(), held.end());
    if (!held.empty()) problem.SetManifold(x.data(), new ceres::SubsetManifold(P, held));
    cost->hold(held);
    ceres::Solve(so, &problem, &summary);
    cost->hold({});
  };

  // 1. The joint without friction from the linear fit's plant: the valve's pressure drop and the
  // leakage's share with it.
  std::vector<double> none = q;
  centred_sse(none, r);
  solve(none, {kLnFc, kLnRatio});
  const ceres::Solver::Summary summary_none = summary;
  const double sse_none = centred_sse(none, r);
  // 2. The joint with friction, in rounds: a scan of the valve (leakage share, pressure drop) and
  // the friction (f_c, f_s = f_c or 1.5 f_c) on a plant (the first round's the linear fit's, then
  // the best joint's so far), the cores sharing the candidates, each log's y0 at its residuals'
  // mean; then Levenberg-Marquardt on everything from the scan's best. Under heavy friction the
  // cost has minima near the truth's; the plant of one (4 % off) is near enough for the next scan
  // to start in the truth's. The rounds end when one finds no lower minimum.
  std::vector<double> with = none;
  ceres::Solver::Summary summary_with = summary_none;
  double best = kInf;
  for (int round = 0; round < kHydraulicFitRounds; ++round) {
    const double before = best;
    const std::vector<double> base = round == 0 ? q : with;
    std::vector<std::vector<double>> candidates;
    const auto add = [&](const std::vector<double>& plant, double share, double kappa) {
      for (double f = 3e-3; f < 1.5; f *= 1.6)
        for (const double ratio : {1.0, 1.5}) {
          std::vector<double> x = plant;
          x[kShare] = share;
          x[kKappa] = kappa;
          x[kLnFc] = std::log(f);
          x[kLnRatio] = std::log(ratio);
          candidates.push_back(std::move(x));
        }
    };
    for (const double share : {0.02, 0.1, 0.3, 0.6})
      for (const double kappa : {0.0, 0.15, 0.3, 0.5}) add(base, share, kappa);
    const std::size_t on_base = candidates.size();
    // In the first round also plants faster and less damped than the linear fit's: friction eats
    // drive (the joint looks slower) and damps the motion (it looks more damped), so the truth
    // may lie that way (Table 1 plant 4 at a tenth of the capacity: K 24 % above the linear
    // fit's, zeta half of it); a coarser valve grid on each, and their best is one more start.
    if (round == 0)
      for (const double k : {1.0, 1.15, 1.3})
        for (const double z : {1.0, 0.5}) {
          if (k == 1.0 && z == 1.0) continue;
          std::vector<double> plant = base;
          plant[kLnK] += std::log(k);
          plant[kLnZeta] += std::log(z);
          for (const double share : {0.1, 0.3})
            for (const double kappa : {0.0, 0.3}) add(plant, share, kappa);
        }
    // Ranked by the squared error about each log's mean and trend: the bias is held at the
    // start's, and a bias off by a count moves an integrating joint by a ramp the candidate's
    // friction is not to blame for.
    std::vector<double> values(candidates.size(), kInf);
    analysis::detail::parallel_for(candidates.size(), [&](std::size_t begin, std::size_t end) {
      std::vector<double> e(r.size());
      for (std::size_t i = begin; i < end; ++i)
        if (std::isfinite(centred_sse(candidates[i], e))) values[i] = detrended_sse(logs, e);
    }, 2);
    std::vector<std::size_t> order(candidates.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
    // The best candidate, and in the first round the best whose friction is 4 times another's
    // (the scan on the linear fit's plant, which is off, ranks the friction's levels poorly).
    std::vector<std::size_t> starts;
    for (const std::size_t i : order) {
      if (!std::isfinite(values[i]) || starts.size() >= (round == 0 ? kHydraulicFitStarts : 1)) break;
      if (i >= on_base) continue;
      const bool near = std::any_of(starts.begin(), starts.end(), [&](std::size_t s) {
        return std::abs(candidates[s][kLnFc] - candidates[i][kLnFc]) < std::log(4.0);
      });
      if (!near) starts.push_back(i);
    }
    for (const std::size_t i : order)
      if (i >= on_base && std::isfinite(values[i])) {
        starts.push_back(i);
        break;
      }
    // Where the best joint so far ended on the ratio's bound (f_s = f_c), also the best of the
    // scan's other friction shape (f_s = 1.5 f_c): a minimum on a bound may be the bound's, not
    // the log's (Table 1 plant 1 at a tenth of the capacity ended there with K 8 % off and twice
    // the truth's squared error; from the other shape's best it found the truth, K within 0.5 %).
    if (round > 0 && !starts.empty() && with[kLnRatio] < 1e-6)
      for (const std::size_t i : order)
        if (i < on_base && std::isfinite(values[i]) && candidates[i][kLnRatio] != candidates[starts.front()][kLnRatio]) {
          starts.push_back(i);
          break;
        }
    for (const std::size_t i : starts) {
      std::vector<double> x = candidates[i];
      solve(x, {});
      const double v = centred_sse(x, r);
      if (v < best) best = v, with = x, summary_with = summary;
    }
    // A round that found no lower minimum ends them (each solve goes to its minimum's bottom: a
    // loose one stopped 70 % above it on the bundled heavy-friction log and ended the rounds early).
    if (!(best < 0.98 * before)) break;
  }

  const double sse_with = centred_sse(with, r);
  // The residuals' variance and correlation time at `with`.
  double sigma2 = 0.0, tau = 1.0;
  const auto statistics = [&](std::vector<double>& x) {
    ceres::Problem problem(po);
    problem.AddResidualBlock(cost, nullptr, x.data());
    cost->residuals(x.data(), r.data());
    tau = correlation_time(logs, r);
    return Eigen::MatrixXd(tau * covariance(problem, P, cost->rows(), &sigma2));
  };
  Eigen::MatrixXd cq = statistics(with);
  // 3. Friction the log does not show is not claimed: the fit with it must leave less squared
  // error than the fit without by more than chance, 13.8 residual variances (chi-squared's
  // 99.9 % point for the friction's 2 degrees of freedom) scaled by the residuals' correlation.
  const double chance = 13.8 * tau * sigma2;
  const bool shows_friction = sse_none - sse_with > chance;
  q = shows_friction ? with : none;
  if (!shows_friction) cq = statistics(q);
  PlantFit fit = start;
  fit.domain = "time";
  fit.points = cost->rows();
  const HydraulicEstimate e = cost->estimate(q.data());
  // theta = [K, 1 / wn^2, 2 zeta / wn] of the linearization.
  fit.theta = {e.velocity_gain, 1.0 / (e.wn_rad_s * e.wn_rad_s), 2.0 * e.zeta / e.wn_rad_s};
  judge(fit, m, shows_friction ? summary_with : summary_none);
  // The covariance of [theta, bias, y0...] from q's: theta's rows by the chain rule.
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(3 + 1 + static_cast<Eigen::Index>(logs.size()), P);
  G(0, kLnK) = e.velocity_gain;
  G(1, kLnWn) = -2.0 / (e.wn_rad_s * e.wn_rad_s);
  G(2, kLnWn) = -2.0 * e.zeta / e.wn_rad_s;
  G(2, kLnZeta) = 2.0 * e.zeta / e.wn_rad_s;
  G(3, kBias) = 1.0;
  for (std::size_t l = 0; l < logs.size(); ++l) G(4 + static_cast<Eigen::Index>(l), kY0 + static_cast<Eigen::Index>(l)) = 1.0;
  std::vector<double> lin = fit.theta;
  lin.push_back(q[kBias]);
  for (std::size_t l = 0; l < logs.size(); ++l) lin.push_back(q[static_cast<std::size_t>(kY0) + l]);
  take_time_domain_parameters(fit, m, lin, G * cq * G.transpose());
  fit.deadzone_counts = kNaN;
  HydraulicEstimate h = e;
  h.leakage_share_stddev = std::sqrt(std::max(cq(kShare, kShare), 0.0));
  h.supply_acceleration_stddev = q[kKappa] > 0.0 ? h.supply_acceleration / q[kKappa] * std::sqrt(std::max(cq(kKappa, kKappa), 0.0)) : kInf;
  h.coulomb_acceleration_stddev = h.coulomb_acceleration * std::sqrt(std::max(cq(kLnFc, kLnFc), 0.0));
  h.stiction_acceleration_stddev =
      h.stiction_acceleration *
      std::sqrt(std::max(cq(kLnFc, kLnFc) + cq(kLnRatio, kLnRatio) + 2.0 * cq(kLnFc, kLnRatio), 0.0));
  if (!shows_friction) {
    h.coulomb_acceleration = h.stiction_acceleration = 0.0;
    h.coulomb_acceleration_stddev = h.stiction_acceleration_stddev = kNaN;
    fit.friction_note = fmt::format(
        "the log shows no friction: Karnopp friction (f_c = {:.3g}, f_s = {:.3g} rad/s^2) leaves {:.3g} rad^2 of squared "
        "error against {:.3g} without, under what chance gives ({:.3g}); the joint without it stands",
        cost->estimate(with.data()).coulomb_acceleration, cost->estimate(with.data()).stiction_acceleration, sse_with,
        sse_none, chance);
  }
  // A joint that does not explain the log leaves residuals that follow the motion, not the noise:
  // their correlation time was 1.0-1.6 samples on the fits of sweep sim --rig hydraulic logs
  // that came within 0.5 % (friction up to 2 % of the capacity), 2,000 where the fit stopped
  // in another minimum (10 %: the joint stuck at every reversal, the linear start 18 % off in K).
  if (tau > kHydraulicFitMaxCorrelation && fit.converged) {
    fit.converged = false;
    fit.message = fmt::format(
        "the hydraulic joint does not explain the log: its residuals ({:.3g} mrad RMS) stay correlated over {:.0f} "
        "samples (more than {:g}: the motion's, not noise); under heavy friction the fit stops in another minimum",
        1e3 * std::sqrt(sigma2), tau, kHydraulicFitMaxCorrelation);
  }
  if (q[kKappa] <= 0.0) {
    h.supply_acceleration = kInf;  // the valve shows no pressure drop
    h.supply_acceleration_stddev = kNaN;
  }
  // A joint whose oil the fit made stiff past what the log resolves has no linearization to
  // write (Table 1 plant 3 at 5 % of the capacity, from a start faster than the linear fit's: wn
  // to infinity, the damping left to a friction 30 times the truth's, and residuals that passed
  // the correlation's test).
  const double nyquist = std::numbers::pi / logs.front()->sample_time_s;
  if (fit.converged && !(std::isfinite(e.wn_rad_s) && e.wn_rad_s < nyquist && std::isfinite(e.zeta) && e.zeta > 0.0)) {
    fit.converged = false;
    fit.message = fmt::format("the hydraulic fit drove the joint's resonance to {:.4g} rad/s (zeta {:.3g}), beyond what the "
                              "log resolves (its Nyquist frequency {:.4g} rad/s): no linearization to write; under heavy "
                              "friction the fit stops in another minimum",
                              e.wn_rad_s, e.zeta, nyquist);
  }
  fit.hydraulic = h;
  fit.nrmse_fit_percent = nrmse_fit_percent(logs, sigma2 * std::max<double>(1.0, static_cast<double>(cost->rows()) - P));
  return fit;
}

}  // namespace loopsmith::ident
