// Base-sensor gain files (loopsmith-files(5)): what tune-basesensor writes and the runtime's
// P + base-sensor controller (runtime/base_sensor_control.hpp, [MFBS] Eqs. 8-9) runs.
//
//   format = "loopsmith-basesensor-gains"
//   version = 1
//   sample_time_s = 0.007
//   integral_limit_counts = 2047.0
//   output_limit_counts = 2047.0
//   [tuning]                      # the tuned set, joint 3's; the joints' follow by inertia
//   K_p = 2003.3  K_ff = 186.08  K_int = 1923.0
//   [[joint]]                     # three, base to forearm: what the loop runs
//   name = "joint1"  K_p = ...  K_ff = ...  K_int = ...
// Units: K_p [Nm/rad], K_ff [counts/Nm], K_int [counts/(Nm s)].
#pragma once

#include <string>
#include <string_view>

#include "loopsmith/model/basesensor_gains.hpp"

namespace loopsmith::io {

std::string format_basesensor_gains(const model::BaseSensorGainFile& g);
/// Throws InputError naming the file, line and field for anything the controller cannot run.
model::BaseSensorGainFile parse_basesensor_gains(std::string_view text, const std::string& source);
model::BaseSensorGainFile read_basesensor_gains(const std::string& path);

}  // namespace loopsmith::io
