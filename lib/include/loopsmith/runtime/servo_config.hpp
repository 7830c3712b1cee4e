// What the runtime needs to run one joint's compensator: plain values, fixed sizes, nothing
// to allocate. core/io reads a gain file (loopsmith-files(5)) and hands this over; the
// runtime never parses a file.
//
// The compensator has the paper's structure ([HDTS] Eq. 1 and step 3): a lead-lag part as
// a cascade of second-order sections, plus a parallel integral path ki/s with the paper's
// anti-windup: the integral is clamped, and reduced at once when the error changes sign.
#pragma once

#include <array>
#include <cstddef>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/biquad.hpp"

namespace loopsmith::runtime {

inline constexpr std::size_t kMaxSections = 8;
/// Joints one loop runs, at most (runtime/executive.hpp).
inline constexpr std::size_t kMaxJoints = 16;

enum class IntegralRule {
  kTrapezoidal,   ///< I += ki T (e + e_prev) / 2, the Tustin integrator
  kForwardEuler,  ///< I += ki T e_prev, the zero-order-hold integrator
};

struct ServoCompConfig {
  /// Sample time of the loop. Unit: [s]
  double sample_time_s = 1.0 / 120.0;
  /// The lead-lag part, in cascade; sections beyond n_sections are unused.
  std::array<BiquadCoefficients, kMaxSections> sections{};
  std::size_t n_sections = 0;
  /// Integral gain of the parallel path ki/s; 0 for none. Unit: [counts/(rad s)]
  double ki = 0.0;
  IntegralRule integral_rule = IntegralRule::kTrapezoidal;
  /// Clamp on the integral term's magnitude. Unit: [counts]
  double integral_limit_counts = kDacMaxCounts;
  /// On a change of sign of the error, the integral is multiplied by this (0: cleared).
  double integral_sign_change_factor = 0.0;
  /// The command saturates at +- this. Unit: [counts]
  double output_limit_counts = kDacMaxCounts;
};

}  // namespace loopsmith::runtime
