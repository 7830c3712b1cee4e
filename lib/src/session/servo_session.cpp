#include "loopsmith/session/servo_session.hpp"

#include <chrono>
#include <cmath>
#include <exception>
#include <fmt/format.h>
#include <memory>
#include <optional>
#include <thread>

#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/runtime/spsc_ring.hpp"

namespace loopsmith::session {

void ServoRunOptions::validate(double T) const {
  if (!(duration_s > 0.0 && std::isfinite(duration_s)))
    throw UsageError(fmt::format("`ServoRunOptions::duration_s` {} must be a positive time", duration_s));
  const double periods = duration_s / T;
  if (!(periods >= 1.0))
    throw UsageError(fmt::format("`ServoRunOptions::duration_s` {} s is shorter than one period ({} s)", duration_s, T));
  if (!(periods < 1e15))
    throw UsageError(fmt::format("`ServoRunOptions::duration_s` {} s is {:.3g} periods: more than a run can count",
                                 duration_s, periods));
}

namespace {

// Drains the ring into the log file on its own thread; a failed write is kept and rethrown by
// finish(), the log then unpublished.
class LogWriter {
 public:
  LogWriter(const std::string& path, runtime::SpscRing<runtime::LogRecord>& ring) : file_(path), ring_(ring) {
    file_.write("t,r,y,u,integral,status\n");
    thread_ = std::thread([this] { loop(); });
  }
  ~LogWriter() {
    done_.store(true);
    if (thread_.joinable()) thread_.join();
  }
  void finish() {
    done_.store(true);
    thread_.join();
    if (error_) std::rethrow_exception(error_);
    file_.commit();
  }

 private:
  void loop() {
    try {
      runtime::LogRecord rec;
      fmt::memory_buffer buf;
      auto drain = [&] {
        while (ring_.pop(rec)) {
          const auto nz = [](double v) { return v == 0.0 ? 0.0 : v; };  // -0 written as 0 (the same value)
          fmt::format_to(std::back_inserter(buf), "{},{},{},{},{},{}\n", nz(rec.t), nz(rec.r), nz(rec.y), nz(rec.u),
                         nz(rec.integral), static_cast<int>(rec.status));
          if (buf.size() > (1 << 16)) {
            file_.write({buf.data(), buf.size()});
            buf.clear();
          }
        }
      };
      while (!done_.load()) {
        drain();
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
      drain();
      file_.write({buf.data(), buf.size()});
    } catch (...) {
      error_ = std::current_exception();
      // Keep draining so that the loop never blocks on a full ring; nothing more is written.
      runtime::LogRecord rec;
      while (!done_.load()) {
        while (ring_.pop(rec)) {
        }
        std::this_thread::sleep_for(std::chrono::microseconds(200));
      }
    }
  }

  io::OutputFile file_;
  runtime::SpscRing<runtime::LogRecord>& ring_;
  std::atomic<bool> done_{false};
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace

ServoRunResult run_servo(const model::GainFileJoint& joint, runtime::JointIo& io, const runtime::Trajectory& trajectory,
                         const ServoRunOptions& o, runtime::GainMailbox* mailbox, const std::atomic<bool>& stop) {
  ServoRunResult r;
  r.sample_time_s = 1.0 / joint.sample_rate_hz;
  o.validate(r.sample_time_s);
  runtime::ServoComp servo(model::servo_config(joint));
  std::unique_ptr<runtime::SpscRing<runtime::LogRecord>> ring;
  std::optional<LogWriter> writer;
  if (!o.log_path.empty()) {
    ring = std::make_unique<runtime::SpscRing<runtime::LogRecord>>(1 << 16);
    writer.emplace(o.log_path, *ring);
  }
  runtime::ExecutiveOptions eo;
  eo.sample_time_s = r.sample_time_s;
  eo.periods = static_cast<long>(std::llround(o.duration_s / r.sample_time_s));
  eo.lockstep = o.lockstep;
  eo.compute_delay_samples = joint.compute_delay_samples;
  runtime::Executive exec(eo);
  r.stats = exec.run(servo, io, trajectory, ring.get(), mailbox, stop);
  if (writer) writer->finish();
  r.log_dropped = ring ? ring->dropped() : 0;
  return r;
}

}  // namespace loopsmith::session
