#include "loopsmith/runtime/executive.hpp"

#include <time.h>

#include <algorithm>
#include <cmath>
#include <thread>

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
}  // namespace

Executive::Executive(const ExecutiveOptions& options) : opt_(options) {
  if (!opt_.lockstep) lateness_us_.reserve(static_cast<std::size_t>(std::max(0L, opt_.periods)));
}

LoopStats Executive::run(ServoComp& servo, JointIo& io, const Trajectory& traj, SpscRing<LogRecord>* log,
                         GainMailbox* mailbox, const std::atomic<bool>& stop) noexcept {
  LoopStats st;
  const long period_ns = static_cast<long>(std::llround(opt_.sample_time_s * 1e9));
  timespec start{}, deadline{}, now{};
  clock_gettime(CLOCK_MONOTONIC, &start);
  deadline = start;
  ServoCompConfig next{};
  double held = 0.0;  // the command computed in the period before (compute_delay_samples = 1)
  for (long k = 0; k < opt_.periods && !stop.load(std::memory_order_relaxed); ++k) {
    if (!opt_.lockstep) {
      clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, nullptr);
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double late = diff_us(now, deadline);
      if (lateness_us_.size() < lateness_us_.capacity()) lateness_us_.push_back(late);
      if (late > period_ns * 1e-3) ++st.overruns;
      add_ns(deadline, period_ns);
    }
    if (mailbox && mailbox->take(next) && servo.switch_gains(next)) ++st.reloads;
    const double t = static_cast<double>(k) * opt_.sample_time_s;
    const double r = traj.at(t);
    const double y = io.read();
    ServoOutput o;
    const bool starved = io.starved();
    if (starved) {
      // The watchdog: no valid measurement for too long, so no new command from stale data.
      o.status = ServoStatus::kFault;
      o.integral_counts = servo.integral();
      ++st.starved;
    } else {
      o = servo.step(r, y);
    }
    io.report_status(static_cast<std::uint16_t>(o.status));
    if (opt_.compute_delay_samples == 1) {
      if (o.status == ServoStatus::kFault) held = 0.0;  // the safe output at once, and nothing stale after it
      else std::swap(held, o.command_counts);
    }
    io.write(o.command_counts);
    if (o.status == ServoStatus::kFault && !starved) ++st.faults;
    if (log) {
      const LogRecord rec{t, r, y, o.command_counts, o.integral_counts, static_cast<std::uint8_t>(o.status)};
      if (opt_.lockstep) {
        while (!log->try_push(rec)) std::this_thread::yield();  // a simulation loses nothing
      } else {
        log->push(rec);  // real time never waits: a full ring drops and counts
      }
    }
    ++st.periods;
  }
  clock_gettime(CLOCK_MONOTONIC, &now);
  st.wall_time_s = diff_us(now, start) * 1e-6;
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
