// Quantities with units on the command line (loopsmith(7), "Units"): an angle is written with its
// unit, `5deg`, `0.087rad` or `87mrad`; a bare number is refused, since 5 could be degrees or
// radians and the difference is a factor of 57. Inside, angles are rad.
#pragma once

#include <string>
#include <string_view>

namespace loopsmith::io {

/// "5deg" -> 0.0872665 rad; throws UsageError naming `what` (the flag) and the unit choices.
double parse_angle(std::string_view text, const std::string& what);

/// "20s", "500ms", "2min" -> seconds.
double parse_duration(std::string_view text, const std::string& what);

}  // namespace loopsmith::io
