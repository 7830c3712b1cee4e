// Gain file TOML (loopsmith-files(5)), the format of model/gains.hpp. Several joints in one
// file, one [[joint]] each:
//
//   format = "loopsmith-gains"
//   version = 1
//   [[joint]]
//   name = "elbow"
//   sample_rate_hz = 120.0
//   [joint.compensator]            # the continuous design, as in a compensator file
//   gain = 10000.0 ...
//   [joint.discrete]               # what the loop runs
//   method = "tustin"  prewarp_rad_s = 0.0
//   sections = [[b0, b1, b2, a1, a2], ...]     # cascade, in powers of 1/z, a0 = 1
//   ki = 100.0  integral_rule = "trapezoidal"
//   [joint.runtime]
//   output_limit_counts = 2047.0  integral_limit_counts = 1000.0  integral_sign_change_factor = 0.0
//   [joint.design]                 # the record
//   ...
#pragma once

#include <optional>
#include <string>
#include <string_view>

#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/model/gains.hpp"

namespace loopsmith::io {

std::string format_gain_file(const model::GainFile& g);
/// Validates: sections finite with poles inside the unit circle, positive sample rate and limits.
model::GainFile parse_gain_file(std::string_view text, const std::string& source);
model::GainFile read_gain_file(const std::string& path);

/// What servo-run runs: a servo gain file or a base-sensor gain file (io/basesensor_gains.hpp),
/// told by its `format`; or both, when a servo gain file's [arm] base_sensor_gains names a
/// base-sensor gain file (read from this file's folder; InputError when it is missing, or when its
/// sample time is not every joint's period).
struct RunnableGains {
  std::optional<model::GainFile> servo;
  std::optional<model::BaseSensorGainFile> base_sensor;
};
RunnableGains read_runnable_gains(const std::string& path);

}  // namespace loopsmith::io
