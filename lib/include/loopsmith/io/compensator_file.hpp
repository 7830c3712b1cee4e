// Compensator TOML (loopsmith-files(5)): a [compensator] table, either the paper's form
//   gain, zeros_rad_s, poles_rad_s, ki  meaning  Gc(s) = gain prod(s/z + 1)/prod(s/p + 1) + ki/s
// ([HDTS] Eq. 1: gain = 10000.0, zeros_rad_s = [0.2], poles_rad_s = [0.06, 15.0], ki = 100.0)
// or `num` / `den` in descending powers of s. Exactly one of the two forms.
#pragma once

#include <string>
#include <string_view>

#include "loopsmith/model/compensator.hpp"

namespace loopsmith::io {

model::Compensator parse_compensator(std::string_view text, const std::string& source);
model::Compensator read_compensator(const std::string& path);

}  // namespace loopsmith::io
