// The loop executive: runs a ServoComp on a joint's I/O at its sample rate with absolute
// deadlines (clock_nanosleep on CLOCK_MONOTONIC with TIMER_ABSTIME), or in lockstep as fast as
// the I/O allows (simulation). Each period: read, step, write, and push a log record into a
// lock-free ring that another thread drains. A new gain set handed over by another thread
// (SIGHUP reload) is taken at the start of a period, bumplessly. Nothing here allocates once
// run() has started, except the jitter record sized before it.
#pragma once

#include <atomic>
#include <cstdint>
#include <vector>

#include "loopsmith/runtime/servo_comp.hpp"
#include "loopsmith/runtime/spsc_ring.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::runtime {

/// One period's record.
struct LogRecord {
  double t = 0.0;         ///< Unit: [s]
  double r = 0.0;         ///< reference. Unit: [rad]
  double y = 0.0;         ///< measurement. Unit: [rad]
  double u = 0.0;         ///< command. Unit: [counts]
  double integral = 0.0;  ///< integral term. Unit: [counts]
  std::uint8_t status = 0;
};

/// A joint's I/O, as a backend provides it.
class JointIo {
 public:
  virtual ~JointIo() = default;
  /// The measurement for this period. Unit: [rad]
  virtual double read() noexcept = 0;
  /// The command for this period. Unit: [counts]
  virtual void write(double command_counts) noexcept = 0;
  /// No valid measurement for too long (a watchdog): the executive then commands 0.
  virtual bool starved() const noexcept { return false; }
  /// The servo's status for this period, for backends that report it.
  virtual void report_status(std::uint16_t status) noexcept { (void)status; }
};

/// A gain set handed from another thread to the loop: the writer fills it and publishes; the
/// loop takes it at its next period.
class GainMailbox {
 public:
  /// Writer side; false while the previous set has not been taken yet.
  bool publish(const ServoCompConfig& c) noexcept {
    if (ready_.load(std::memory_order_acquire)) return false;
    cfg_ = c;
    ready_.store(true, std::memory_order_release);
    return true;
  }
  /// Loop side.
  bool take(ServoCompConfig& c) noexcept {
    if (!ready_.load(std::memory_order_acquire)) return false;
    c = cfg_;
    ready_.store(false, std::memory_order_release);
    return true;
  }

 private:
  ServoCompConfig cfg_{};
  std::atomic<bool> ready_{false};
};

struct ExecutiveOptions {
  double sample_time_s = 1.0 / 120.0;  ///< Unit: [s]
  long periods = 0;                    ///< how many to run (the duration)
  bool lockstep = false;               ///< as fast as possible, no clock
  /// The command computed from sample k is written at k + this (0 or 1; a gain file's
  /// compute_delay_samples): with 1, each period writes the command of the period before (0 in
  /// the first), and the log's u is what was written. A fault's safe output (and the watchdog's) is not
  /// delayed, and clears the held command.
  int compute_delay_samples = 0;
};

struct LoopStats {
  long periods = 0;
  long overruns = 0;       ///< periods that started more than one period late
  long faults = 0;         ///< periods in the safe state
  long reloads = 0;        ///< gain sets switched to
  long starved = 0;        ///< periods the I/O's watchdog commanded the safe output
  double jitter_p50_us = 0.0, jitter_p99_us = 0.0, jitter_max_us = 0.0;  ///< wake-up lateness
  double wall_time_s = 0.0;
};

class Executive {
 public:
  explicit Executive(const ExecutiveOptions& options);  // sizes the jitter record
  /// Runs until the periods are done or stop is set. log may be null.
  LoopStats run(ServoComp& servo, JointIo& io, const Trajectory& trajectory, SpscRing<LogRecord>* log,
                GainMailbox* mailbox, const std::atomic<bool>& stop) noexcept;

 private:
  ExecutiveOptions opt_;
  std::vector<double> lateness_us_;
};

}  // namespace loopsmith::runtime
