// A chart of a servo-run log (t, r, y, u, ...): reference and position over time, and the
// command on a second chart below, as one SVG.
#pragma once

#include <string>

#include "loopsmith/model/log_table.hpp"

namespace loopsmith::report {

/// InputError when the log lacks t, r, y or u.
std::string run_log_svg(const model::LogTable& log, const std::string& title);

}  // namespace loopsmith::report
