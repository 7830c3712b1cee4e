// Quantities with units on the command line (loopsmith(7), "Units"). Every flag whose quantity
// could be read in more than one unit (an angle, a duration, a frequency of a trajectory, an
// angular rate) is written with its unit, `5deg`, `500ms`, `0.1Hz`, `2deg/s`, and read here, by
// one parser with one set of rules and messages. A bare number is refused everywhere: 0.001
// could be rad or deg, a factor of 57, and the refusal shows both readings. Flags whose unit is
// fixed by their name (`--w-min` rad/s, `--sample-rate` Hz, `--gm` dB, `--pm` deg, counts) take a
// plain number in that unit and nothing else. Inside, angles are rad, times s, rates rad/s.
#pragma once

#include <string>
#include <string_view>

namespace loopsmith::io {

/// What a flag carries, and so which units it takes and which unit the value is returned in.
enum class Quantity {
  kAngle,             ///< deg, rad, mrad -> rad
  kDuration,          ///< s, ms, min -> s
  kFrequency,         ///< Hz, kHz, rad/s -> Hz
  kAngularFrequency,  ///< rad/s, Hz, kHz -> rad/s
  kAngularRate,       ///< deg/s, rad/s, mrad/s -> rad/s
};

/// The unit a Quantity is returned in ("rad", "s", "Hz", "rad/s").
std::string_view base_unit(Quantity q);

/// "5deg" -> 0.0872665 (rad), "500ms" -> 0.5 (s), "2rad/s" -> 0.3183 (Hz) for kFrequency.
/// Throws UsageError "WHAT TEXT: ..." naming the units the quantity takes; a bare number,
/// an unknown unit, a non-finite value and trailing text are all refused.
double parse_quantity(std::string_view text, Quantity q, const std::string& what);

inline double parse_angle(std::string_view text, const std::string& what) {
  return parse_quantity(text, Quantity::kAngle, what);
}
inline double parse_duration(std::string_view text, const std::string& what) {
  return parse_quantity(text, Quantity::kDuration, what);
}

}  // namespace loopsmith::io
