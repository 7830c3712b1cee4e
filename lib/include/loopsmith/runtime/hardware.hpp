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

/// A DAC of other than 12 bits (a gain file's dac_bits): commands are whole counts in
/// [-2^(bits-1), 2^(bits-1) - 1]. Bits from 2 to 24.
inline constexpr int kDacBitsMin = 2, kDacBitsMax = 24, kDacBitsDefault = 12;
inline double dac_max_counts(int bits) noexcept { return std::ldexp(1.0, bits - 1) - 1.0; }
inline double dac_min_counts(int bits) noexcept { return -std::ldexp(1.0, bits - 1); }
inline double dac_output(double command_counts, int bits) noexcept {
  const double u = std::round(command_counts), lo = dac_min_counts(bits), hi = dac_max_counts(bits);
  return u < lo ? lo : (u > hi ? hi : u);
}

/// A resolver's reading in counts, 0 .. 2^bits - 1 and wrapping at each turn (a gain file's
/// resolver_bits), made a continuous angle: the first reading is taken within half a turn of 0
/// (counts at or above 2^(bits-1) read as negative), each later one as the smallest step from the
/// one before. A step of a quarter turn or more in one period is refused: from counts alone a
/// step of s and one of s - a turn look the same, so the direction of a step near half a turn is a
/// guess, and a quarter leaves the margin that noise and acceleration need (the rate is too low
/// for the motion). Bits from 4 to 24.
inline constexpr int kResolverBitsMin = 4, kResolverBitsMax = 24;

class ResolverUnwrap {
 public:
  enum class Result : unsigned char { kOk, kNotACount, kStepTooLarge };
  ResolverUnwrap() noexcept = default;  ///< off: readings are angles already
  explicit ResolverUnwrap(int bits) noexcept
      : counts_(std::ldexp(1.0, bits)), rad_per_count_(2.0 * std::numbers::pi / counts_) {}
  bool active() const noexcept { return counts_ > 0.0; }
  /// The continuous angle for a reading. Unit: [counts] in, [rad] out
  Result update(double reading_counts, double& angle_rad) noexcept {
    if (!active()) {
      angle_rad = reading_counts;
      return Result::kOk;
    }
    if (!(reading_counts >= 0.0 && reading_counts < counts_ && reading_counts == std::floor(reading_counts)))
      return Result::kNotACount;
    if (!started_) {
      unwrapped_ = reading_counts >= 0.5 * counts_ ? reading_counts - counts_ : reading_counts;
      started_ = true;
    } else {
      double step = reading_counts - last_;
      if (step >= 0.5 * counts_) step -= counts_;
      if (step < -0.5 * counts_) step += counts_;
      if (std::abs(step) >= 0.25 * counts_) return Result::kStepTooLarge;
      unwrapped_ += step;
    }
    last_ = reading_counts;
    angle_rad = unwrapped_ * rad_per_count_;
    return Result::kOk;
  }
  void reset() noexcept { started_ = false, last_ = unwrapped_ = 0.0; }

 private:
  double counts_ = 0.0;  // counts a turn; 0: off
  double rad_per_count_ = 0.0;
  bool started_ = false;
  double last_ = 0.0, unwrapped_ = 0.0;  // the last reading; the continuous count (exact: whole numbers)
};

}  // namespace loopsmith::runtime
