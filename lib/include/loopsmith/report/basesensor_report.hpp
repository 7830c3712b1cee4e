// tune-basesensor's report: per task, the RMS and maximum errors of PI (the 75 % rule), of the
// searched PI and of P + base sensor, and the improvement 1 - bs_rms / pi_rms, as [MFBS]'s
// Tables 1-3 give them; as a table or as JSON (man/tune-basesensor.1).
#pragma once

#include <string>

#include "loopsmith/design/basesensor_tuning.hpp"
#include "loopsmith/runtime/base_sensor_control.hpp"

namespace loopsmith::report {

std::string format_basesensor_table(const design::BaseSensorTuningResult& r);
std::string format_basesensor_json(const design::BaseSensorTuningResult& r, const runtime::BaseSensorGains<3>& joints);

}  // namespace loopsmith::report
