#include "loopsmith/runtime/executive.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <thread>

#include "loopsmith/runtime/error.hpp"

namespace loopsmith::runtime {

namespace {
constexpr long kNs = 1000000000L;
void add_ns(timespec& t, long ns) noexcept {
  t.tv_nsec += ns;
  while (t.tv_nsec >= kNs) {
    t.tv_nsec -= kNs;
    ++t.tv_sec;
  }
}
double diff_us(const timespec& a, const timespec& b) noexcept {  // a - b
  return static_cast<double>(a.tv_sec - b.tv_sec) * 1e6 + static_cast<double>(a.tv_nsec - b.tv_nsec) * 1e-3;
}

void check_loop_config(const JointLoopConfig& l, std::size_t index) {
  const std::string joint = "joint " + std::to_string(index + 1);
  if (l.compute_delay_samples != 0 && l.compute_delay_samples != 1)
    throw SetupError(joint + ": compute_delay_samples must be 0 or 1");
  if (l.resolver_bits != 0 && (l.resolver_bits < kResolverBitsMin || l.resolver_bits > kResolverBitsMax))
    throw SetupError(joint + ": resolver_bits must be 0 (angles) or " + std::to_string(kResolverBitsMin) + " to " +
                     std::to_string(kResolverBitsMax));
  if (!(l.range.position_min_rad < l.range.position_max_rad))
    throw SetupError(joint + ": the position range is empty");
}

constexpr auto kFault = static_cast<std::uint8_t>(ServoStatus::kFault);
}  // namespace

ArmLoop::ArmLoop(FaultPolicy policy) : policy_(policy) { joints_.reserve(kMaxJoints); }

std::size_t ArmLoop::add_servo(const ServoCompConfig& c, const JointLoopConfig& l, const Trajectory& reference) {
  if (joints_.size() >= kMaxJoints) throw SetupError("an arm has at most " + std::to_string(kMaxJoints) + " joints");
  check_loop_config(l, joints_.size());
  if (!ServoComp::fits(c)) throw SetupError("joint " + std::to_string(joints_.size() + 1) + ": the gain set does not fit");
  Joint j{ServoComp(c, l.range), l.resolver_bits ? ResolverUnwrap(l.resolver_bits) : ResolverUnwrap(),
          l.compute_delay_samples, &reference, false};
  joints_.push_back(j);
  return joints_.size() - 1;
}

std::size_t ArmLoop::add_base_sensor(const BaseSensorController<3>& controller, const std::array<JointLoopConfig, 3>& l,
                                     const std::array<const Trajectory*, 3>& references) {
  if (base_sensor_) throw SetupError("an arm has one group of base-sensor joints");
  if (joints_.size() + 3 > kMaxJoints) throw SetupError("an arm has at most " + std::to_string(kMaxJoints) + " joints");
  bs_first_ = joints_.size();
  for (std::size_t i = 0; i < 3; ++i) {
    check_loop_config(l[i], joints_.size());
    if (!references[i]) throw SetupError("a base-sensor joint needs its reference");
    Joint j{ServoComp(ServoCompConfig{}, l[i].range), l[i].resolver_bits ? ResolverUnwrap(l[i].resolver_bits) : ResolverUnwrap(),
            l[i].compute_delay_samples, references[i], true};
    joints_.push_back(j);
  }
  base_sensor_.emplace(controller);
  return bs_first_;
}

bool ArmLoop::step(double t, const ArmReading& in, bool starved, std::array<double, kMaxJoints>& command,
                   std::array<LogRecord, kMaxJoints>& rec) noexcept {
  const std::size_t n = joints_.size();
  bool any_fault = false;
  // Measurements: each joint's angle, a resolver's counts unwrapped.
  for (std::size_t i = 0; i < n; ++i) {
    Joint& j = joints_[i];
    double y = 0.0;
    const ResolverUnwrap::Result res = j.resolver.update(in.position[i], y);
    if (res == ResolverUnwrap::Result::kOk) {
      j.y = y;
    } else if (j.base_sensor) {
      bs_faulted_ = true;
    } else {
      j.servo.trip(res == ResolverUnwrap::Result::kNotACount ? ServoFault::kResolverReading : ServoFault::kResolverStep);
    }
    rec[i] = LogRecord{t, j.reference->at(t), j.y, 0.0, 0.0, 0, static_cast<std::uint8_t>(i)};
    command[i] = 0.0;
  }
  if (starved) {
    // The watchdog: no valid measurement for too long, so no new command from stale data.
    for (std::size_t i = 0; i < n; ++i) {
      Joint& j = joints_[i];
      rec[i].status = kFault;
      rec[i].integral = j.base_sensor ? base_sensor_->integral()[i - bs_first_] : j.servo.integral();
      j.held = 0.0;
    }
    return false;
  }
  // Servo joints.
  for (std::size_t i = 0; i < n; ++i) {
    Joint& j = joints_[i];
    if (j.base_sensor) continue;
    if (arm_faulted_) j.servo.trip(ServoFault::kArm);
    const ServoOutput o = j.servo.step(rec[i].r, j.y);
    command[i] = o.command_counts;
    rec[i].integral = o.integral_counts;
    rec[i].status = static_cast<std::uint8_t>(o.status);
  }
  // The base-sensor group: one controller for its three joints.
  if (base_sensor_) {
    if (arm_faulted_) bs_faulted_ = true;
    std::array<double, 3> qd{}, q{}, u{};
    for (std::size_t k = 0; k < 3; ++k) {
      qd[k] = rec[bs_first_ + k].r;
      q[k] = joints_[bs_first_ + k].y;
    }
    if (!bs_started_) {
      base_sensor_->start(in.base);  // the gravity wrench, latched at the start of the motion
      bs_started_ = true;
    }
    const bool ok = !bs_faulted_ && base_sensor_->step(qd, q, in.base, u) == BaseSensorStatus::kOk;
    if (!ok) {
      bs_faulted_ = true;
      u.fill(0.0);
    }
    for (std::size_t k = 0; k < 3; ++k) {
      command[bs_first_ + k] = u[k];
      rec[bs_first_ + k].integral = base_sensor_->integral()[k];
      rec[bs_first_ + k].status = ok ? 0 : kFault;
    }
  }
  for (std::size_t i = 0; i < n; ++i) any_fault = any_fault || rec[i].status == kFault;
  if (any_fault && policy_ == FaultPolicy::kArm && !arm_faulted_) {
    // The arm's safe state, in this very period: every joint commands 0 and is latched.
    arm_faulted_ = true;
    for (std::size_t i = 0; i < n; ++i) {
      if (!joints_[i].base_sensor) joints_[i].servo.trip(ServoFault::kArm);
      rec[i].status = kFault;
      command[i] = 0.0;
    }
    if (base_sensor_) bs_faulted_ = true;
  }
  // The computation's delay, and the record of what is written.
  for (std::size_t i = 0; i < n; ++i) {
    Joint& j = joints_[i];
    if (j.delay == 1) {
      if (rec[i].status == kFault) j.held = 0.0;  // the safe output at once, and nothing stale after it
      else std::swap(j.held, command[i]);
    }
    rec[i].u = command[i];
  }
  return any_fault;
}

bool ArmLoop::switch_gains(const ArmGains& g) noexcept {
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (!joints_[i].base_sensor && !ServoComp::fits(g.servo[i])) return false;
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (!joints_[i].base_sensor) joints_[i].servo.switch_gains(g.servo[i]);
  return true;
}

Executive::Executive(const ExecutiveOptions& options) : opt_(options) {
  if (!opt_.lockstep) lateness_us_.reserve(static_cast<std::size_t>(std::max(0L, opt_.periods)));
}

LoopStats Executive::run(ArmLoop& arm, ArmIo& io, SpscRing<LogRecord>* log, GainMailbox* mailbox,
                         const std::atomic<bool>& stop) noexcept {
  LoopStats st;
  st.n_joints = arm.joints();
  const std::size_t n = arm.joints();
  const long period_ns = static_cast<long>(std::llround(opt_.sample_time_s * 1e9));
  timespec start{}, deadline{}, now{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  deadline = start;
  ArmGains next{};
  ArmReading reading{};
  std::array<double, kMaxJoints> command{};
  std::array<LogRecord, kMaxJoints> rec{};
  std::array<std::uint8_t, kMaxJoints> status{};
  for (long k = 0; k < opt_.periods && !stop.load(std::memory_order_relaxed); ++k) {
    if (!opt_.lockstep) {
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double late = diff_us(now, deadline);
      if (lateness_us_.size() < lateness_us_.capacity()) lateness_us_.push_back(late);
      if (late > period_ns * 1e-3) ++st.overruns;
      add_ns(deadline, period_ns);
    }
    if (mailbox && mailbox->take(next) && arm.switch_gains(next)) ++st.reloads;
    const double t = static_cast<double>(k) * opt_.sample_time_s;
    io.read(reading);
    const bool starved = io.starved();
    const bool faulted = arm.step(t, reading, starved, command, rec);
    for (std::size_t i = 0; i < n; ++i) status[i] = rec[i].status;
    io.report_status(status);
    io.write(command);
    if (starved) ++st.starved;
    if (faulted) ++st.faults;
    if (faulted && arm.arm_faulted() && st.arm_fault_period < 0) st.arm_fault_period = k;
    for (std::size_t i = 0; i < n; ++i) {
      JointStats& js = st.joint[i];
      if (rec[i].status == kFault) {
        if (!starved) ++js.fault_periods;
        continue;
      }
      if (rec[i].status == static_cast<std::uint8_t>(ServoStatus::kSaturated)) ++js.saturated_periods;
      const double e = rec[i].r - rec[i].y;
      js.sum_sq_error += e * e;
      js.max_error_rad = std::max(js.max_error_rad, std::abs(e));
      ++js.error_periods;
    }
    if (log) {
      if (opt_.lockstep) {
        for (std::size_t i = 0; i < n; ++i)
          while (!log->try_push(rec[i])) std::this_thread::yield();  // a simulation loses nothing
      } else {
        log->push_all(rec.data(), n);  // real time never waits: a full ring drops the period and counts
      }
    }
    ++st.periods;
  }
  clock_gettime(CLOCK_MONOTONIC, &now);
  st.wall_time_s = diff_us(now, start) * 1e-6;
  for (std::size_t i = 0; i < n; ++i) {
    JointStats& js = st.joint[i];
    js.rms_error_rad = js.error_periods ? std::sqrt(js.sum_sq_error / static_cast<double>(js.error_periods)) : 0.0;
  }
  if (!lateness_us_.empty()) {
    std::vector<double>& v = lateness_us_;
    std::sort(v.begin(), v.end());
    st.jitter_p50_us = v[v.size() / 2];
    st.jitter_p99_us = v[std::min(v.size() - 1, v.size() * 99 / 100)];
    st.jitter_max_us = v.back();
  }
  return st;
}

}  // namespace loopsmith::runtime
