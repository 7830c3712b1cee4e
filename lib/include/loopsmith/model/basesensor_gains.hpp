// Gains of the two fine-motion controllers of [MFBS]: PI position control (the paper's
// benchmark) and P + base-sensor control (Eqs. 8-9), and the base-sensor gain file that
// tune-basesensor writes (io/basesensor_gains.hpp reads and writes it).
#pragma once

#include "loopsmith/runtime/base_sensor_control.hpp"

namespace loopsmith::model {

/// PI position control of one joint: u = k_p e + k_i * integral of e.
struct PiGains {
  double k_p = 0.0;  ///< Unit: [counts/rad]
  double k_i = 0.0;  ///< Unit: [counts/(rad s)]
};

/// P + base-sensor gains for joint 3 ([MFBS] Eqs. 8-9); the other joints follow by inertia
/// (sim/fine_motion.hpp).
struct BaseSensorTuning {
  double K_p = 0.0;    ///< Unit: [Nm/rad]
  double K_ff = 0.0;   ///< Unit: [counts/Nm]
  double K_int = 0.0;  ///< Unit: [counts/(Nm s)]
};

/// A base-sensor gain file: the tuned set and the per-joint gains the loop runs.
struct BaseSensorGainFile {
  double sample_time_s = 0.007;        ///< Unit: [s]
  BaseSensorTuning tuning;             ///< joint 3's, as tuned
  runtime::BaseSensorGains<3> joints;  ///< per joint, with the limits
};

}  // namespace loopsmith::model
