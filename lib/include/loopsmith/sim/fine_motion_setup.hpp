// The simulated Titan II a fine-motion task runs on, and the maps between the base-sensor gains
// ([MFBS] Eqs. 8-9) and the loop they set. The base-sensor gains are tuned as one set for joint 3
// and carried to joints 1 and 2 by their inertias at the reference posture (K_p ~ J, K_ff ~ 1/J,
// K_int ~ 1/J): the three products that set the loop, K_ff K_p, K_int K_p and K_int J, are then
// the same at every joint, whose actuators share the plant's linearization (sim::from_plant).
#pragma once

#include <Eigen/Dense>

#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/runtime/base_sensor_control.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/sim/titan_arm.hpp"

namespace loopsmith::sim {

/// The same controller by what sets its loop. Linearized in motion (tau_est = J qdd, gravity's
/// change neglected) on the joint K / (s (a s^2 + b s + 1)), Eq. 8 is V = (K_ff + K_int / s) K_p e
/// - K_int J qd, and the closed loop's characteristic polynomial is
///     a s^4 + b s^3 + (1 + g) s^2 + K P s + K I,   P = K_ff K_p, I = K_int K_p, g = K K_int J
/// (derived here, not in [MFBS]): PI's (g = 0) with the s^2 term raised by the torque loop's
/// velocity feedback, so that Routh's limit on the position gain, P < b (1 + g) / (a K) for small
/// I, grows with g. Tuning in (P, I, g) searches the loop's own coordinates.
struct BaseSensorLoop {
  double P = 0.0;  ///< K_ff K_p, position gain. Unit: [counts/rad]
  double I = 0.0;  ///< K_int K_p, integral gain. Unit: [counts/(rad s)]
  double g = 0.0;  ///< K K_int J, the torque loop's velocity-feedback gain. Unit: [1]
};

struct FineMotionSetup {
  TitanArmOptions arm;                          ///< payload_n is the task's
  Eigen::Vector3d q0{0.0, 0.5, -1.0};           ///< start and centre posture. Unit: [rad]
  double integral_limit_counts = runtime::kDacMaxCounts;  ///< both controllers' integral clamp. Unit: [counts]
};

/// The per-joint gains for the runtime: joint 3's, carried to joints 1 and 2 by inertia.
runtime::BaseSensorGains<3> joint_gains(const FineMotionSetup& s, const model::BaseSensorTuning& g);

/// (P, I, g) to joint 3's K_p, K_ff, K_int and back (K: the plant's velocity gain, J: joint 3's
/// inertia at the reference posture). g must be positive.
model::BaseSensorTuning from_loop(const FineMotionSetup& s, const BaseSensorLoop& l);
BaseSensorLoop to_loop(const FineMotionSetup& s, const model::BaseSensorTuning& g);

/// Joint i's inertia at the reference posture, without payload (the scale of joint_gains). Unit: [kg m^2]
Eigen::Vector3d reference_inertias(const FineMotionSetup& s);

}  // namespace loopsmith::sim
