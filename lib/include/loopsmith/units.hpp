// The units every part of loopsmith shares (loopsmith(7), "Units"): angles are rad inside the
// code and the files, degrees only where a person reads them. The hardware's own units, the
// DAC's counts and the resolver's count, are the runtime's (runtime/hardware.hpp).
#pragma once

#include <numbers>

namespace loopsmith {

/// Degrees to radians: angle_rad = angle_deg * kRadPerDeg.
inline constexpr double kRadPerDeg = std::numbers::pi / 180.0;
/// Radians to degrees: angle_deg = angle_rad * kDegPerRad.
inline constexpr double kDegPerRad = 180.0 / std::numbers::pi;

}  // namespace loopsmith
