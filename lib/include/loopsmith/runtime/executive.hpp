// The loop executive: runs an arm's controllers (runtime::ArmLoop: a ServoComp per servo joint,
// P + base-sensor control on three joints) on the arm's I/O at one sample rate, with absolute
// deadlines (clock_nanosleep on CLOCK_MONOTONIC with TIMER_ABSTIME), or in lockstep as fast as
// the I/O allows (simulation). Each period: read every joint, step every controller, write every
// command, and push one log record a joint into a lock-free ring that another thread drains. A
// new gain set handed over by another thread (SIGHUP reload) is taken at the start of a period,
// bumplessly, by every servo joint or by none. Nothing here allocates once run() has started,
// except the jitter record sized before it. One joint is the arm of one joint: the same loop.
//
// Faults: a joint's fault (its servo's, its resolver's) puts that joint in its safe state
// (command 0, states held, latched). Under FaultPolicy::kArm (a gain file's default) the whole arm
// goes to its safe state in the same period: every joint commands 0 from that period on.
// Under kJoint only the faulted joint (or the base-sensor group it belongs to: one controller
// drives the three) does. The I/O's watchdog (no valid measurement for too long) commands 0 on
// every joint while it lasts, without latching.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "loopsmith/runtime/base_sensor_control.hpp"
#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/runtime/servo_comp.hpp"
#include "loopsmith/runtime/spsc_ring.hpp"
#include "loopsmith/runtime/trajectory.hpp"

namespace loopsmith::runtime {

/// One joint's record for one period.
struct LogRecord {
  double t = 0.0;         ///< Unit: [s]
  double r = 0.0;         ///< reference. Unit: [rad]
  double y = 0.0;         ///< measurement (unwrapped, for a resolver in counts). Unit: [rad]
  double u = 0.0;         ///< command written. Unit: [counts]
  double integral = 0.0;  ///< integral term. Unit: [counts]
  std::uint8_t status = 0;
  std::uint8_t joint = 0;  ///< index in the arm
};

/// One period's measurements.
struct ArmReading {
  /// Per joint: the angle [rad], or for a joint with resolver_bits the resolver's count (0 ..
  /// 2^bits - 1) that the loop unwraps.
  std::array<double, kMaxJoints> position{};
  Wrench base;  ///< the base sensor's wrench (arms with base-sensor joints)
};

/// An arm's I/O, as a backend provides it.
class ArmIo {
 public:
  virtual ~ArmIo() = default;
  virtual void read(ArmReading& reading) noexcept = 0;
  /// The commands for this period, per joint. Unit: [counts]
  virtual void write(const std::array<double, kMaxJoints>& command_counts) noexcept = 0;
  /// No valid measurement for too long (a watchdog): the executive then commands 0.
  virtual bool starved() const noexcept { return false; }
  /// The joints' statuses for this period (ServoStatus values), for backends that report them.
  virtual void report_status(const std::array<std::uint8_t, kMaxJoints>& status) noexcept { (void)status; }
};

enum class FaultPolicy : std::uint8_t {
  kArm,    ///< any joint's fault takes the whole arm to its safe state
  kJoint,  ///< only the faulted joint (or base-sensor group)
};

/// How the loop meets one joint's hardware.
struct JointLoopConfig {
  ServoRange range;               ///< a measurement outside is a fault
  int resolver_bits = 0;          ///< 0: the I/O gives the angle; else counts of this resolver, unwrapped
  int compute_delay_samples = 0;  ///< 0 or 1: the command computed from sample k is written at k + this
};

/// A gain set per servo joint (indexed by the joint's place in the arm), handed over whole.
struct ArmGains {
  std::array<ServoCompConfig, kMaxJoints> servo{};
};

/// A gain set handed from another thread to the loop: the writer fills it and publishes; the
/// loop takes it at its next period.
class GainMailbox {
 public:
  /// Writer side; false while the previous set has not been taken yet.
  bool publish(const ArmGains& g) noexcept {
    if (ready_.load(std::memory_order_acquire)) return false;
    gains_ = g;
    ready_.store(true, std::memory_order_release);
    return true;
  }
  /// Loop side.
  bool take(ArmGains& g) noexcept {
    if (!ready_.load(std::memory_order_acquire)) return false;
    g = gains_;
    ready_.store(false, std::memory_order_release);
    return true;
  }

 private:
  ArmGains gains_{};
  std::atomic<bool> ready_{false};
};

/// The controllers of one arm and what each period does with them. Set up (add_...) before the
/// loop; step() and switch_gains() never allocate and never throw.
class ArmLoop {
 public:
  explicit ArmLoop(FaultPolicy policy = FaultPolicy::kArm);

  /// A servo joint; returns its index. Throws SetupError when the arm is full, the config would
  /// not run, or the resolver's bits or the delay break their rules. The reference must outlive
  /// the loop.
  std::size_t add_servo(const ServoCompConfig& config, const JointLoopConfig& loop, const Trajectory& reference);
  /// The three joints of P + base-sensor control, base to forearm, appended in order; returns
  /// the first one's index. At most one group an arm.
  std::size_t add_base_sensor(const BaseSensorController<3>& controller, const std::array<JointLoopConfig, 3>& loop,
                              const std::array<const Trajectory*, 3>& references);

  std::size_t joints() const noexcept { return joints_.size(); }
  bool is_base_sensor(std::size_t joint) const noexcept { return joints_[joint].base_sensor; }
  FaultPolicy policy() const noexcept { return policy_; }

  /// One period at time t. starved: the I/O's watchdog is up (every command 0, nothing latched).
  /// Fills command and one record per joint; returns true when any joint is in its safe state
  /// for a fault (not for starving).
  bool step(double t, const ArmReading& in, bool starved, std::array<double, kMaxJoints>& command,
            std::array<LogRecord, kMaxJoints>& records) noexcept;

  /// Every servo joint switches (bumplessly) or none does.
  bool switch_gains(const ArmGains& gains) noexcept;

  bool arm_faulted() const noexcept { return arm_faulted_; }
  /// A servo joint's controller (for tests and statistics).
  const ServoComp& servo(std::size_t joint) const noexcept { return joints_[joint].servo; }

 private:
  struct Joint {
    ServoComp servo;
    ResolverUnwrap resolver;
    int delay = 0;
    const Trajectory* reference = nullptr;
    bool base_sensor = false;
    double held = 0.0;  // the command of the period before (delay 1)
    double y = 0.0;     // the last measurement read as an angle
  };
  FaultPolicy policy_;
  std::vector<Joint> joints_;
  std::optional<BaseSensorController<3>> base_sensor_;
  std::size_t bs_first_ = 0;
  bool bs_started_ = false, bs_faulted_ = false;
  bool arm_faulted_ = false;
};

struct ExecutiveOptions {
  double sample_time_s = 1.0 / 120.0;  ///< Unit: [s]
  long periods = 0;                    ///< how many to run (the duration)
  bool lockstep = false;               ///< as fast as possible, no clock
};

/// Per joint, over the run.
struct JointStats {
  long fault_periods = 0;      ///< periods in the safe state for a fault
  long saturated_periods = 0;  ///< periods at the output limit
  double rms_error_rad = 0.0;  ///< of r - y over the periods the joint ran. Unit: [rad]
  double max_error_rad = 0.0;  ///< Unit: [rad]
  double sum_sq_error = 0.0;   ///< (for the RMS)
  long error_periods = 0;
};

struct LoopStats {
  long periods = 0;
  long overruns = 0;       ///< periods that started more than one period late
  long faults = 0;         ///< periods with a joint in the safe state for a fault
  long reloads = 0;        ///< gain sets switched to
  long starved = 0;        ///< periods the I/O's watchdog commanded the safe output
  long arm_fault_period = -1;  ///< the period the arm went to its safe state (kArm policy); -1: never
  double jitter_p50_us = 0.0, jitter_p99_us = 0.0, jitter_max_us = 0.0;  ///< wake-up lateness
  double wall_time_s = 0.0;
  std::size_t n_joints = 0;
  std::array<JointStats, kMaxJoints> joint{};
};

class Executive {
 public:
  explicit Executive(const ExecutiveOptions& options);  // sizes the jitter record
  /// Runs until the periods are done or stop is set. log may be null.
  LoopStats run(ArmLoop& arm, ArmIo& io, SpscRing<LogRecord>* log, GainMailbox* mailbox,
                const std::atomic<bool>& stop) noexcept;

 private:
  ExecutiveOptions opt_;
  std::vector<double> lateness_us_;
};

}  // namespace loopsmith::runtime
