// A reference trajectory (runtime/trajectory.hpp) from what a user writes: step:ANGLE,
// ramp:RATE, triangle:ANGLE,FREQ, sine:ANGLE,FREQ, or csv:FILE (a log CSV with columns t [s] and
// r [rad], or r_<joint> for one joint of an arm, read by its header).
#pragma once

#include <string>

#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::io {

/// Throws UsageError naming `what` (where the spec came from) on a bad spec, InputError on a
/// bad trajectory file. column: csv:FILE's reference column (r_<joint> for one joint of several).
runtime::Trajectory parse_trajectory(const std::string& spec, const std::string& what, const std::string& column = "r");

/// A table trajectory from a log CSV's `t` and reference column; InputError on a missing column,
/// times that do not increase or values that are not finite.
runtime::Trajectory read_trajectory_csv(const std::string& path, const std::string& column = "r");

}  // namespace loopsmith::io
