// Compensator TOML (DESIGN.md): a [compensator] table, either the paper's form
//   gain, zeros_rad_s, poles_rad_s, ki  meaning  Gc(s) = gain prod(s/z + 1)/prod(s/p + 1) + ki/s
// (Eq. 1 of seed 000: gain = 10000.0, zeros_rad_s = [0.2], poles_rad_s = [0.06, 15.0], ki = 100.0)
// or `num` / `den` in descending powers of s. Exactly one of the two forms.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::io {

struct Compensator {
  enum class Form { kPaper, kPolynomial };
  Form form = Form::kPaper;
  std::string name;                 ///< optional `name`
  double gain = 0.0;                ///< paper form: DC gain of the lead-lag part. Unit: [counts/rad]
  std::vector<double> zeros_rad_s;  ///< paper form: lead corner frequencies. Unit: [rad/s]
  std::vector<double> poles_rad_s;  ///< paper form: lag corner frequencies. Unit: [rad/s]
  double ki = 0.0;                  ///< paper form: parallel integral gain. Unit: [counts/(rad s)]
  lti::TransferFunction tf;         ///< Gc(s), either form
  int line = 0;                     ///< line of the [compensator] header
};

Compensator parse_compensator(std::string_view text, const std::string& source);
Compensator read_compensator(const std::string& path);

}  // namespace loopsmith::io
