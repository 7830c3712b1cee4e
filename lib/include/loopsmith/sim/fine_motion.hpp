// Fine motion on the simulated Titan II (seed 001, section 4 and Tables 1-3): the paper's
// tasks, run under PI position control or P + base-sensor control (Eqs. 8-9), and the test for
// a joint that oscillates at rest.
//
// Tasks (seed 001's experiments): joint 3 tracking a 1.5 deg and a 0.5 deg triangle at 0.1 Hz,
// a 1 deg sine at 0.1 Hz with and without a 210 N payload at the tool, and a 15 mm radius
// circle of the tool point at 0.166 rpm made by joints 2 and 3 (inverse kinematics offline,
// every control period). Errors are the true joint angle's (not the resolver's) in degrees,
// and for the circle the joint-space error carried to the tool point, |p(q_d) - p(q)|, in mm.
//
// Controllers, each joint its own loop at the 7 ms period, on the resolver's reading:
//   PI:               u = k_p e + k_i * integral of e                     e = q_d - q
//   P + base sensor:  runtime::BaseSensorController<3> (Eqs. 8-9), gravity latched at the start.
// The base-sensor gains are tuned as one set for joint 3 and carried to joints 1 and 2 by their
// inertias at the reference posture (K_p ~ J, K_ff ~ 1/J, K_int ~ 1/J): the three products
// that set the loop, K_ff K_p, K_int K_p and K_int J, are then the same at every joint, whose
// actuators share the plant's linearization (sim::from_plant).
#pragma once

#include <string>
#include <vector>

#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/units.hpp"
#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/runtime/base_sensor_control.hpp"
#include "loopsmith/sim/titan_arm.hpp"

namespace loopsmith::sim {

enum class TaskShape { triangle, sine, circle };

struct FineMotionTask {
  std::string name;
  std::string unit;           ///< "deg" (joint 3's error) or "mm" (tool point)
  TaskShape shape = TaskShape::triangle;
  double amplitude = 0.0;     ///< joint 3's peak (triangle, sine) or the circle's radius. Unit: [rad] or [m]
  double frequency_hz = 0.1;  ///< Unit: [Hz]
  double payload_n = 0.0;     ///< weight at the tool point. Unit: [N]
  double duration_s = 20.0;   ///< Unit: [s]
};

/// Seed 001's tasks: triangles of 1.5 and 0.5 deg, the sine without and with the 210 N
/// payload (its name contains "payload"), the circle (one revolution, 361 s).
std::vector<FineMotionTask> paper_tasks();

/// The short names of paper_tasks(), in its order: triangle-1.5, triangle-0.5, sine, sine-payload, circle.
const std::vector<std::string>& task_ids();
/// The paper's task of that short name; UsageError listing the names otherwise.
FineMotionTask task_by_id(const std::string& id);

/// The same controller by what sets its loop. Linearized in motion (tau_est = J qdd, gravity's
/// change neglected) on the joint K / (s (a s^2 + b s + 1)), Eq. 8 is V = (K_ff + K_int / s) K_p e
/// - K_int J qd, and the closed loop's characteristic polynomial is
///     a s^4 + b s^3 + (1 + g) s^2 + K P s + K I,   P = K_ff K_p, I = K_int K_p, g = K K_int J
/// (derived here, not in the seed): PI's (g = 0) with the s^2 term raised by the torque loop's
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

struct TaskRun {
  double rms = 0.0;  ///< Unit: the task's (deg or mm)
  double max = 0.0;  ///< Unit: the task's
};

/// The reference, one sample per control period: q_d for the three joints. Unit: [rad]
std::vector<Eigen::Vector3d> task_reference(const FineMotionSetup& s, const FineMotionTask& t);

/// Task t run under gains g from its reference (task_reference(s, t)), which a tuning computes
/// once for its many runs of a task: the circle's inverse kinematics is half a run's cost.
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::PiGains& g);
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::BaseSensorTuning& g);
/// The same, computing the reference.
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::PiGains& g);
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::BaseSensorTuning& g);

/// At rest: a step of `step_rad` on joints 2 and 3, then held. The motion after `settle_s`
/// (peak to peak of the true angles, largest joint) tells a joint that keeps oscillating from
/// one that has settled, stuck or not.
struct RestTest {
  double step_rad = 0.2 * kRadPerDeg;  ///< Unit: [rad]
  double settle_s = 4.0;    ///< Unit: [s]
  double window_s = 6.0;    ///< Unit: [s]
  double payload_n = 0.0;   ///< Unit: [N]
  /// Oscillating: peak to peak over the window above this (two resolver quanta). Unit: [rad]
  double threshold_rad = 2.0 * 0.087 * kRadPerDeg;
};

/// The joints' motion over the window, the largest joint's each.
struct RestMotion {
  double peak_to_peak_rad = 0.0;  ///< Unit: [rad]
  double reversals_per_s = 0.0;   ///< changes of the direction of motion. Unit: [1/s]
  double moving_fraction = 0.0;   ///< of the window's periods in which the joint slipped
};

RestMotion rest_motion(const FineMotionSetup& s, const model::PiGains& g, const RestTest& r = {});
RestMotion rest_motion(const FineMotionSetup& s, const model::BaseSensorTuning& g, const RestTest& r = {});

}  // namespace loopsmith::sim
