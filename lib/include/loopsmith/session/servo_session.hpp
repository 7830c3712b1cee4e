// What servo-run does around the runtime's executive (runtime/executive.hpp): an arm's joints
// (the servo joints of a gain file, the three joints of a base-sensor gain file, or both) run
// in one loop against an I/O backend for a while, every period's records leaving the loop
// through the lock-free ring to a writer thread and into a log CSV written whole or not at all,
// gain sets handed over by another thread (SIGHUP) switched to between periods, and the run's
// statistics. The loop itself stays the runtime's: nothing here runs inside a period.
//
// The log: `t,r,y,u,integral,status` for a single joint (as a one-joint run has always written
// it), `t,r_<joint>,y_<joint>,u_<joint>,integral_<joint>,status_<joint>,...` for several.
#pragma once

#include <atomic>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "loopsmith/model/basesensor_gains.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::session {

/// The joints one loop runs: servo joints, then (when there is one) the base-sensor group's
/// three, base to forearm, named joint1, joint2, joint3.
struct ArmSpec {
  double sample_time_s = 1.0 / 120.0;  ///< Unit: [s]
  runtime::FaultPolicy policy = runtime::FaultPolicy::kArm;
  std::vector<model::GainFileJoint> servo;
  std::optional<model::BaseSensorGainFile> base_sensor;
  /// Every joint's name, in the loop's order.
  std::vector<std::string> names() const;
  std::size_t joints() const { return servo.size() + (base_sensor ? 3 : 0); }
  /// The first base-sensor joint's index (servo.size()).
  std::size_t base_sensor_first() const { return servo.size(); }
};

/// The servo joints of g that selection names, in the selection's order (every joint, in the
/// file's order, when it is empty). UsageError naming `what` (the flag) for a name not in the
/// file, a name given twice, more than 16 joints, or joints of different sample rates.
ArmSpec arm_spec(const model::GainFile& g, const std::vector<std::string>& selection, const std::string& source,
                 const std::string& what);
/// The same with the base-sensor joints of the same arm ([arm] base_sensor_gains) after them:
/// selection names servo joints only (the group of three runs whole). UsageError when the rates differ.
ArmSpec arm_spec(const model::GainFile& g, const model::BaseSensorGainFile& base_sensor,
                 const std::vector<std::string>& selection, const std::string& source, const std::string& what);
/// The three joints of a base-sensor gain file.
ArmSpec arm_spec(const model::BaseSensorGainFile& g);

/// The running arm's servo joints' gains from a new gain file (SIGHUP): Error when a joint is
/// gone from it or its sample rate changed.
runtime::ArmGains reload_gains(const ArmSpec& running, const model::GainFile& g);

/// The runtime's loop for the spec, each joint tracking its reference (one per joint, in the
/// loop's order; they must outlive the loop).
runtime::ArmLoop make_arm_loop(const ArmSpec& spec, const std::vector<runtime::Trajectory>& references);

struct ServoRunOptions {
  double duration_s = 20.0;  ///< how long to run. Unit: [s]
  bool lockstep = false;     ///< as fast as the I/O allows, no clock (simulation, replay)
  std::string log_path;      ///< the log CSV; empty: none
  /// Throws UsageError naming the field that breaks a rule, given the joint's sample time.
  void validate(double sample_time_s) const;
};

struct ServoRunResult {
  runtime::LoopStats stats;
  std::size_t log_dropped = 0;  ///< records the ring had no room for
  double sample_time_s = 0.0;   ///< Unit: [s]
  std::vector<std::string> joints;  ///< the names, in the loop's order
};

/// Runs the arm on io until the duration is over or stop is set. Throws Error when the log
/// cannot be written whole (nothing is published then).
ServoRunResult run_servo(const ArmSpec& spec, runtime::ArmIo& io, const std::vector<runtime::Trajectory>& references,
                         const ServoRunOptions& options, runtime::GainMailbox* mailbox, const std::atomic<bool>& stop);

}  // namespace loopsmith::session
