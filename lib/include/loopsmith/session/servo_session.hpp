// What servo-run does around the runtime's executive (runtime/executive.hpp): a gain file's joint
// run against an I/O backend for a while, every period's record leaving the loop through the
// lock-free ring to a writer thread and into a log CSV written whole or not at all, gain sets
// handed over by another thread (SIGHUP) switched to between periods, and the run's statistics.
// The loop itself stays the runtime's: nothing here runs inside a period.
#pragma once

#include <atomic>
#include <cstddef>
#include <string>

#include "loopsmith/model/gains.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::session {

struct ServoRunOptions {
  double duration_s = 20.0;  ///< how long to run. Unit: [s]
  bool lockstep = false;     ///< as fast as the I/O allows, no clock (simulation, replay)
  std::string log_path;      ///< the log CSV (t, r, y, u, integral, status); empty: none
  /// Throws UsageError naming the field that breaks a rule, given the joint's sample time.
  void validate(double sample_time_s) const;
};

struct ServoRunResult {
  runtime::LoopStats stats;
  std::size_t log_dropped = 0;  ///< records the ring had no room for
  double sample_time_s = 0.0;   ///< Unit: [s]
};

/// Runs the joint's compensator on io until the duration is over or stop is set. Throws Error
/// when the log cannot be written whole (nothing is published then).
ServoRunResult run_servo(const model::GainFileJoint& joint, runtime::JointIo& io, const runtime::Trajectory& trajectory,
                         const ServoRunOptions& options, runtime::GainMailbox* mailbox, const std::atomic<bool>& stop);

}  // namespace loopsmith::session
