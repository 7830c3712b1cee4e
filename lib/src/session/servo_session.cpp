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
#include "loopsmith/runtime/error.hpp"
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
  LogWriter(const std::string& path, const std::vector<std::string>& joints, runtime::SpscRing<runtime::LogRecord>& ring)
      : file_(path), ring_(ring), n_(joints.size()) {
    std::string header = "t";
    for (const auto& name : joints) {
      const std::string sfx = joints.size() == 1 ? "" : "_" + name;
      for (const char* c : {"r", "y", "u", "integral", "status"}) header += fmt::format(",{}{}", c, sfx);
    }
    file_.write(header + "\n");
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
      std::size_t in_row = 0;  // the period's records arrive together, joint 0 first
      auto drain = [&] {
        while (ring_.pop(rec)) {
          const auto nz = [](double v) { return v == 0.0 ? 0.0 : v; };  // -0 written as 0 (the same value)
          if (in_row == 0) fmt::format_to(std::back_inserter(buf), "{}", nz(rec.t));
          fmt::format_to(std::back_inserter(buf), ",{},{},{},{},{}", nz(rec.r), nz(rec.y), nz(rec.u), nz(rec.integral),
                         static_cast<int>(rec.status));
          if (++in_row == n_) {
            buf.push_back('\n');
            in_row = 0;
          }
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
  std::size_t n_;
  std::atomic<bool> done_{false};
  std::exception_ptr error_;
  std::thread thread_;
};

}  // namespace

std::vector<std::string> ArmSpec::names() const {
  std::vector<std::string> n;
  for (const auto& j : servo) n.push_back(j.name);
  if (base_sensor)
    for (const char* b : {"joint1", "joint2", "joint3"}) n.emplace_back(b);
  return n;
}

ArmSpec arm_spec(const model::GainFile& g, const std::vector<std::string>& selection, const std::string& source,
                 const std::string& what) {
  ArmSpec s;
  s.policy = g.fault_policy;
  if (selection.empty()) {
    s.servo = g.joints;
  } else {
    for (const auto& name : selection) {
      const model::GainFileJoint* j = g.find(name);
      if (!j) {
        std::string have;
        for (const auto& k : g.joints) have += (have.empty() ? "" : ", ") + k.name;
        throw UsageError(fmt::format("{} {:?}: no such joint in {} (it has {})", what, name, source, have));
      }
      for (const auto& k : s.servo)
        if (k.name == name) throw UsageError(fmt::format("{} {:?}: named twice", what, name));
      s.servo.push_back(*j);
    }
  }
  if (s.servo.size() > runtime::kMaxJoints)
    throw UsageError(fmt::format("{}: {} joints; one loop runs at most {} (choose some with {})", source, s.servo.size(),
                                 runtime::kMaxJoints, what));
  const double rate = s.servo.front().sample_rate_hz;
  for (const auto& j : s.servo)
    if (j.sample_rate_hz != rate)
      throw UsageError(fmt::format("{}: joint {:?} runs at {} Hz, joint {:?} at {} Hz: one loop has one rate (run them "
                                   "apart, choosing with {})",
                                   source, s.servo.front().name, rate, j.name, j.sample_rate_hz, what));
  s.sample_time_s = 1.0 / rate;
  return s;
}

ArmSpec arm_spec(const model::GainFile& g, const model::BaseSensorGainFile& bs, const std::vector<std::string>& selection,
                 const std::string& source, const std::string& what) {
  ArmSpec s = arm_spec(g, selection, source, what);
  if (s.servo.size() + 3 > runtime::kMaxJoints)
    throw UsageError(fmt::format("{}: {} servo joints and 3 base-sensor joints; one loop runs at most {} (choose some with {})",
                                 source, s.servo.size(), runtime::kMaxJoints, what));
  if (std::abs(s.sample_time_s / bs.sample_time_s - 1.0) > 1e-9)
    throw UsageError(fmt::format("{}: the servo joints' period {} s is not the base-sensor joints' {} s: one loop has one rate",
                                 source, s.sample_time_s, bs.sample_time_s));
  for (const auto& j : s.servo)
    if (j.name == "joint1" || j.name == "joint2" || j.name == "joint3")
      throw UsageError(fmt::format("{}: servo joint {:?} has the name of a base-sensor joint (joint1, joint2, joint3 run "
                                   "after the servo joints): rename it",
                                   source, j.name));
  s.base_sensor = bs;
  return s;
}

ArmSpec arm_spec(const model::BaseSensorGainFile& g) {
  ArmSpec s;
  s.sample_time_s = g.sample_time_s;
  s.base_sensor = g;
  return s;
}

runtime::ArmGains reload_gains(const ArmSpec& running, const model::GainFile& g) {
  runtime::ArmGains out;
  for (std::size_t i = 0; i < running.servo.size(); ++i) {
    const model::GainFileJoint* j = g.find(running.servo[i].name);
    if (!j) throw Error(fmt::format("joint {:?} is gone from the gain file", running.servo[i].name));
    if (j->sample_rate_hz != running.servo[i].sample_rate_hz)
      throw Error(fmt::format("joint {:?}: the sample rate changed; restart to change it", j->name));
    out.servo[i] = model::servo_config(*j);
  }
  return out;
}

runtime::ArmLoop make_arm_loop(const ArmSpec& spec, const std::vector<runtime::Trajectory>& refs) {
  if (refs.size() != spec.joints())
    throw UsageError(fmt::format("{} references for {} joints", refs.size(), spec.joints()));
  runtime::ArmLoop arm(spec.policy);
  try {
    for (std::size_t i = 0; i < spec.servo.size(); ++i)
      arm.add_servo(model::servo_config(spec.servo[i]), model::loop_config(spec.servo[i]), refs[i]);
    if (spec.base_sensor) {
      const std::size_t f = spec.base_sensor_first();
      runtime::BaseSensorController<3> c(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), spec.base_sensor->joints,
                                         spec.base_sensor->sample_time_s);
      arm.add_base_sensor(c, {}, {&refs[f], &refs[f + 1], &refs[f + 2]});
    }
  } catch (const runtime::SetupError& e) {
    throw UsageError(e.what());
  }
  return arm;
}

ServoRunResult run_servo(const ArmSpec& spec, runtime::ArmIo& io, const std::vector<runtime::Trajectory>& refs,
                         const ServoRunOptions& o, runtime::GainMailbox* mailbox, const std::atomic<bool>& stop) {
  ServoRunResult r;
  r.sample_time_s = spec.sample_time_s;
  r.joints = spec.names();
  o.validate(r.sample_time_s);
  runtime::ArmLoop arm = make_arm_loop(spec, refs);
  std::unique_ptr<runtime::SpscRing<runtime::LogRecord>> ring;
  std::optional<LogWriter> writer;
  if (!o.log_path.empty()) {
    ring = std::make_unique<runtime::SpscRing<runtime::LogRecord>>(std::size_t{1} << 16);
    writer.emplace(o.log_path, r.joints, *ring);
  }
  runtime::ExecutiveOptions eo;
  eo.sample_time_s = r.sample_time_s;
  eo.periods = static_cast<long>(std::llround(o.duration_s / r.sample_time_s));
  eo.lockstep = o.lockstep;
  runtime::Executive exec(eo);
  r.stats = exec.run(arm, io, ring.get(), mailbox, stop);
  if (writer) writer->finish();
  r.log_dropped = ring ? ring->dropped() : 0;
  return r;
}

}  // namespace loopsmith::session
