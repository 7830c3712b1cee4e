// An element of model/nonlinearity.hpp from a short spec a user types: relay:M,
// hysteresis:M,h, deadzone:D, saturation:A, backlash:B, stick-slip:D,R, table:x1:y1,x2:y2,...
#pragma once

#include <memory>
#include <string>

#include "loopsmith/model/nonlinearity.hpp"

namespace loopsmith::io {

/// Throws UsageError naming `what` (the option it came from) on a bad spec.
std::unique_ptr<model::Nonlinearity> parse_nonlinearity(const std::string& spec, const std::string& what);

}  // namespace loopsmith::io
