// The CSV files of an identification test (loopsmith-files(5)): the excitation a rig plays
// (`sweep plan`: t, u or r, and the step frequency of a stepped sine) and the log a rehearsal
// writes (`sweep sim`: t, u, y, and r closed loop), each with `#` comment lines first.
#pragma once

#include <string>

#include "loopsmith/model/signals.hpp"

namespace loopsmith::io {

/// column: "u" (a command, counts) or "r" (a reference, rad); comment: lines without their "# ".
std::string format_excitation_csv(const model::Excitation& e, const std::string& column, const std::string& comment);

std::string format_rig_log_csv(const model::RigLog& log, const std::string& comment);

}  // namespace loopsmith::io
