// A swept-sine test as the rig records it (`sweep sim`), so that identification can be
// rehearsed and tested without a rig: the rig's instruments of model/rig.hpp around a plant.
//
// The plant P(s) [rad/counts] is discretized exactly under the zero-order hold at the rig's
// sample time T (x[k+1] = Phi x[k] + Gamma v[k], y[k] = C x[k]: lti::zoh_state_space), v the
// valve command model::run_rig hands it; with friction, the joint the resolver reads is the
// stick-slip element's output on the plant's (the actuator's) path.
#pragma once

#include <cstdint>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/model/rig.hpp"
#include "loopsmith/model/signals.hpp"

namespace loopsmith::ident {

/// The instruments (rate, bias, deadzone, resolver, noise, kp, seed: model::RigInstruments) and
/// the plant's own: its input delay and friction.
struct RigOptions : model::RigInstruments {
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

using model::deadzone;

}  // namespace loopsmith::ident
