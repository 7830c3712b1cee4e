// A swept-sine test as the rig records it (`sweep sim`), so that identification can be
// rehearsed and tested without a rig.
//
// The plant P(s) [rad/counts] is discretized exactly under the zero-order hold at the rig's
// sample time T (x[k+1] = Phi x[k] + Gamma v[k], y[k] = C x[k]: lti::zoh_state_space). Each
// sample k:
//   measured   y_m[k] = q round((y[k] + n[k]) / q)        resolver quantum q, noise n ~ N(0, s^2)
//   command    u[k]   = clip(round(e[k]))                  open loop: the excitation e in counts
//              u[k]   = clip(round(kp (r[k] - y_m[k])))    closed loop: the excitation is r [rad]
//   valve      v[k]   = dz(u[k] + bias)                    dz(s) = sign(s) max(|s| - d, 0)
// clip is the DAC range [-2048, 2047]. The log holds t, u, y_m (and r in closed loop). The
// noise comes from a seeded generator: the same seed gives the same log.
#pragma once

#include <cstdint>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident {

struct RigOptions {
  double sample_rate_hz = 120.0;                 ///< Unit: [Hz]
  double bias_counts = 0.0;                      ///< valve null bias. Unit: [counts]
  double deadzone_counts = 0.0;                  ///< valve overlap, half width. Unit: [counts]
  double resolver_count_rad = 0.0;             ///< 0: no quantization. Unit: [rad]
  double noise_rad = 0.0;                        ///< position noise standard deviation. Unit: [rad]
  double kp_counts_per_rad = 0.0;                ///< > 0: closed loop, excitation is r. Unit: [counts/rad]
  std::uint64_t seed = 1;                        ///< noise generator seed
  /// The command reaches the plant this late (the plant's delay_s), at most
  /// model::kMaxDelaySamples samples. Unit: [s]
  double input_delay_s = 0.0;
  /// > 0: stick-slip friction through the drive's compliance between the plant's output (the
  /// actuator side) and the joint the resolver reads, as df-limitcycle(1) defines it
  /// (model::make_stick_slip): Coulomb deflection and stiction ratio (>= 1). The element follows
  /// the actuator's continuous path between samples: the plant is integrated in kFrictionSubsteps
  /// steps a sample, and each turning point of the path is located by a parabola through the
  /// three substeps around it, so that the joint sticks and breaks free where the actuator turns
  /// and crosses, not only where a sample falls. Not with an input delay. Unit: [rad]
  double coulomb_deflection_rad = 0.0;
  double stiction_ratio = 1.0;
};

/// Substeps a sample of the actuator's path under friction (RigOptions::coulomb_deflection_rad):
/// the joint then follows the continuous path to about 1e-6 of its motion at 90 rad/s and 120 Hz,
/// where moving the element only at the samples is off by 1e-3 of it and more (tests/ident).
inline constexpr int kFrictionSubsteps = 32;

/// Throws UsageError on options that break a rule; the plant must be strictly proper.
model::RigLog simulate_rig(const lti::TransferFunction& plant, const std::vector<double>& excitation, const RigOptions& o);

/// The deadzone nonlinearity above.
inline double deadzone(double s, double d) { return s > d ? s - d : s < -d ? s + d : 0.0; }

}  // namespace loopsmith::ident
