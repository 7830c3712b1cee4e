// Fine motion on the simulated Titan II ([MFBS] section 4 and Tables 1-3): the paper's tasks
// (sim/fine_motion_tasks.hpp) run under PI position control or P + base-sensor control (Eqs. 8-9)
// on the arm of sim/fine_motion_setup.hpp; the rest test is sim/rest_test.hpp.
//
// Controllers, each joint its own loop at the 7 ms period, on the resolver's reading:
//   PI:               u = k_p e + k_i * integral of e                     e = q_d - q
//   P + base sensor:  runtime::BaseSensorController<3> (Eqs. 8-9), gravity latched at the start.
// The circle's joint paths come from inverse kinematics offline, every control period.
#pragma once

#include <vector>

#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/runtime/trajectory.hpp"
#include "loopsmith/sim/fine_motion_setup.hpp"
#include "loopsmith/sim/fine_motion_tasks.hpp"
#include "loopsmith/sim/rest_test.hpp"

namespace loopsmith::sim {

struct TaskRun {
  double rms = 0.0;  ///< Unit: the task's (deg or mm)
  double max = 0.0;  ///< Unit: the task's
};

/// The reference, one sample per control period: q_d for the three joints. Unit: [rad]
std::vector<Eigen::Vector3d> task_reference(const FineMotionSetup& s, const FineMotionTask& t);

/// The same reference as the three joints' table trajectories (point k at k T, T the arm's
/// control period), what a runtime loop tracks.
std::vector<runtime::Trajectory> task_trajectories(const FineMotionSetup& s, const FineMotionTask& t);

/// Task t run under gains g from its reference (task_reference(s, t)), which a tuning computes
/// once for its many runs of a task: the circle's inverse kinematics is half a run's cost.
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::PiGains& g);
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const std::vector<Eigen::Vector3d>& reference,
                 const model::BaseSensorTuning& g);
/// The same, computing the reference.
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::PiGains& g);
TaskRun run_task(const FineMotionSetup& s, const FineMotionTask& t, const model::BaseSensorTuning& g);

}  // namespace loopsmith::sim
