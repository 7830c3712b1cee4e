// The true cycle that a describing-function prediction approximates: the closed loop
// as it runs, the compensator discrete (Tustin sections or a gain file's, and the integral path
// by its rule, with the servo's anti-windup and command limit when a gain file gives them), the
// plant integrated exactly between samples (ZOH), the element between the plant's output x
// (actuator side) and the fed-back joint position y; no reference.
//
// - simulate_cycle runs the loop from the predicted cycle (plant state set to the cycle's first
//   harmonic, the element on its periodic branch) and measures the settled oscillation: half
//   the peak-to-peak of x and y over the last periods, and the frequency from upward crossings.
//   (Started from a step instead, the joint may creep to rest: the cycle and the resting
//   state coexist.)
// - exact_cycle solves for a periodic orbit of the sampled loop, F^N(s) = s over N samples, by
//   Newton's method (shooting) from the simulated orbit, trying the whole numbers of samples
//   near the simulated period; its Floquet multipliers (the eigenvalues of dF^N/ds) give its
//   stability. A sampled loop's orbit need not close after a whole number of samples (it can be
//   quasi-periodic); then no exact orbit is reported, and why.
#pragma once

#include <cmath>
#include <cstdint>
#include <numbers>
#include <optional>
#include <string>

#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/model/compensator.hpp"
#include "loopsmith/model/discrete_compensator.hpp"

namespace loopsmith::analysis {

struct CycleSimOptions {
  double sample_rate_hz = 120.0;  ///< the loop's rate. Unit: [Hz]
  double settle_periods = 60.0;   ///< periods of the predicted cycle to settle (at least 300 s)
  double measure_periods = 10.0;  ///< periods over which the settled cycle is measured
  /// The sections the loop runs, at sample_rate_hz; without them, the compensator by Tustin.
  std::optional<model::DiscreteCompensator> discrete;
  /// The plant's input delay: its delay_s and the loop's (a compensator's delay_s, a gain
  /// file's compute_delay_samples periods), at most model::kMaxDelaySamples samples. Unit: [s]
  double input_delay_s = 0.0;
  /// What the loop feeds back is the joint as the rig measures it: in simulate_cycle with seeded
  /// noise of this deviation, and in both quantized to a resolver of this many bits a turn (0:
  /// the joint itself). exact_cycle's orbit is the noiseless loop's (noise has no periodic
  /// orbit), and with noise ExactCycle::under_noise says whether the loop with it keeps that
  /// orbit; with a resolver, the orbit is the one the loop settles into (a quantizer has no
  /// derivative to shoot with). Units: [rad], [bits]
  double noise_rad = 0.0;
  int resolver_bits = 0;
  std::uint64_t seed = 1;
  /// With a resolver: the position the loop holds, the cycle's centre. The resolver's counts
  /// lie at whole multiples of its count from 0, so under a few counts where the cycle sits among
  /// them sets which cycle the loop has. The rest of the loop is simulated about its rest (the
  /// same about any: the element and the linear loop are; a DAC's rounding of a command a plant
  /// without an integrator needs to hold a position is not modelled). Unit: [rad]
  double reference_rad = 0.0;
  /// The servo's anti-windup and command limit (a gain file's, model::servo_rules), applied as
  /// runtime::ServoComp does, and in simulate_cycle its DAC's whole counts. Without them the
  /// integral runs free and the command is neither limited nor rounded.
  std::optional<model::ServoRules> servo;
};

/// A resolver's count, 2 pi / 2^bits (0 for bits = 0: the joint itself). Unit: [rad]
inline double resolver_count_rad(int bits) { return bits > 0 ? 2.0 * std::numbers::pi / std::ldexp(1.0, bits) : 0.0; }

/// The settled oscillation from the predicted cycle (found = false: it came to rest).
ExactCycle simulate_cycle(const model::Compensator& compensator, const lti::TransferFunction& plant, const model::Nonlinearity& element,
                          const LimitCycle& predicted, const CycleSimOptions& options);

/// The periodic orbit by shooting, seeded from the simulation; an unstable one that no whole
/// number of samples closes, as the edge between rest and growth; read through a resolver, the
/// orbit the loop settles into, closed where its reading repeats exactly (no multipliers: NaN).
/// With noise, also what the noisy loop started on the orbit does (ExactCycle::under_noise).
ExactCycle exact_cycle(const model::Compensator& compensator, const lti::TransferFunction& plant, const model::Nonlinearity& element,
                       const LimitCycle& predicted, const CycleSimOptions& options);

}  // namespace loopsmith::analysis
