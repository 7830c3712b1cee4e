// The joint hardware's units ([HDTS] sections 2.1 and 3): the valve command goes out through a
// 12-bit D/A board ("2^12 implies +-2048"), the joint position comes in from a 12-bit resolver.
// One rule and one name each, for the runtime and for every simulation of the rig.
#pragma once

#include <cmath>
#include <numbers>

namespace loopsmith::runtime {

/// The DAC's range: a command is a whole number of counts in [kDacMinCounts, kDacMaxCounts].
inline constexpr double kDacMinCounts = -2048.0;
inline constexpr double kDacMaxCounts = 2047.0;

/// What the DAC puts out for a command: rounded to a whole count and clipped to its range.
inline double dac_output(double command_counts) noexcept {
  const double u = std::round(command_counts);
  return u < kDacMinCounts ? kDacMinCounts : (u > kDacMaxCounts ? kDacMaxCounts : u);
}

/// One count of the 12-bit resolver, 2 pi / 4096. Unit: [rad]
inline constexpr double kResolverCountRad = 2.0 * std::numbers::pi / 4096.0;

}  // namespace loopsmith::runtime
