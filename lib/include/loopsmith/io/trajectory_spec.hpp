// A reference trajectory (runtime/trajectory.hpp) from what a user writes: step:ANGLE,
// ramp:RATE, triangle:ANGLE,FREQ, sine:ANGLE,FREQ, or csv:FILE (a log CSV with columns t [s] and
// r [rad], or r_<joint> for one joint of an arm, read by its header).
#pragma once

#include <string>
#include <vector>

#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::io {

/// Throws UsageError naming `what` (where the spec came from) on a bad spec, InputError on a
/// bad trajectory file. column: csv:FILE's reference column (r_<joint> for one joint of several).
runtime::Trajectory parse_trajectory(const std::string& spec, const std::string& what, const std::string& column = "r");

/// "JOINT=VALUE" for one joint of an arm, or the bare VALUE for every joint (joint empty). A spec's
/// own text never holds '=' before its ':' (step:5deg), so with value_is_spec a NAME= is told from
/// it. UsageError listing the joints when JOINT is not one of them.
struct JointValue {
  std::string joint, value;
};
JointValue split_joint_value(const std::string& text, const std::vector<std::string>& joints, bool value_is_spec);

/// Every joint's reference from `what`'s values (--trajectory): SPEC for every joint, JOINT=SPEC
/// for one (a later value wins for its joints); csv:FILE reads r, or r_<joint> when one file is
/// every joint's of several. UsageError when a joint is left without one.
std::vector<runtime::Trajectory> parse_joint_trajectories(const std::vector<std::string>& specs,
                                                          const std::vector<std::string>& joints, const std::string& what);

/// A table trajectory from a log CSV's `t` and reference column; InputError on a missing column,
/// times that do not increase or values that are not finite.
runtime::Trajectory read_trajectory_csv(const std::string& path, const std::string& column = "r");

}  // namespace loopsmith::io
