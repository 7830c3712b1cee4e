// servo-run: runs a gain file on a joint at its sample rate (man/servo-run.1).
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <sys/mman.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fmt/format.h>
#include <optional>
#include <sstream>
#include <thread>

#include "common/tool.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/report/run_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::string gains;
  std::string io = "sim";
  std::string plant_file, plant_name, joint;
  bool no_friction = false;
  std::string coulomb_deflection = "1mrad";
  double stiction_ratio = 1.5;
  std::string trajectory = "step:5deg";
  std::string duration = "20s";
  bool afap = false, realtime = false, json = false, quiet = false;
  std::string log;
  std::string svg;
  std::string bind = "127.0.0.1:49152", peer, log_in, y_col = "y", r_col = "r";
  int watchdog_periods = 3;
};

runtime::Trajectory parse_trajectory(const std::string& spec) {
  const auto c = spec.find(':');
  const std::string kind = spec.substr(0, c);
  const std::string args = c == std::string::npos ? "" : spec.substr(c + 1);
  std::vector<std::string> a;
  std::stringstream ss(args);
  for (std::string item; std::getline(ss, item, ',');) a.push_back(item);
  runtime::Trajectory t;
  auto freq = [&](const std::string& s) {
    std::string v = s;
    if (v.size() > 2 && v.substr(v.size() - 2) == "Hz") v = v.substr(0, v.size() - 2);
    try {
      const double f = std::stod(v);
      if (f > 0.0) return f;
    } catch (...) {
    }
    throw UsageError(fmt::format("--trajectory {}: `{}` is not a frequency (e.g. 0.1Hz)", spec, s));
  };
  auto need = [&](std::size_t n, const char* form) {
    if (a.size() != n) throw UsageError(fmt::format("--trajectory {}: write {}", spec, form));
  };
  if (kind == "step") {
    need(1, "step:ANGLE, e.g. step:5deg");
    t.kind = runtime::Trajectory::Kind::kStep;
    t.amplitude_rad = io::parse_angle(a[0], "--trajectory step");
  } else if (kind == "ramp") {
    need(1, "ramp:ANGLE (per second), e.g. ramp:1deg");
    t.kind = runtime::Trajectory::Kind::kRamp;
    t.rate_rad_s = io::parse_angle(a[0], "--trajectory ramp");
  } else if (kind == "triangle" || kind == "sine") {
    need(2, "triangle:ANGLE,FREQ or sine:ANGLE,FREQ, e.g. sine:1deg,0.1Hz");
    t.kind = kind == "sine" ? runtime::Trajectory::Kind::kSine : runtime::Trajectory::Kind::kTriangle;
    t.amplitude_rad = io::parse_angle(a[0], "--trajectory " + kind);
    t.frequency_hz = freq(a[1]);
  } else if (kind == "csv") {
    need(1, "csv:FILE (columns t [s] and r [rad])");
    t.kind = runtime::Trajectory::Kind::kTable;
    const std::string text = io::read_file(a[0]);
    std::stringstream in(text);
    std::string line;
    int ln = 0;
    bool header = true;
    while (std::getline(in, line)) {
      ++ln;
      if (line.empty() || line[0] == '#') continue;
      if (header) {
        header = false;
        if (line.find_first_of("0123456789") != 0 && line.find('t') != std::string::npos) continue;
      }
      double tt = 0, rr = 0;
      char comma = 0;
      std::stringstream ls(line);
      if (!(ls >> tt >> comma >> rr) || comma != ',' || !std::isfinite(tt) || !std::isfinite(rr))
        throw InputError(a[0], ln, "a trajectory row is t,r (numbers)");
      if (!t.t.empty() && !(tt > t.t.back())) throw InputError(a[0], ln, "times must increase");
      t.t.push_back(tt);
      t.r.push_back(rr);
    }
    if (t.t.empty()) throw InputError(a[0], 0, "no trajectory rows");
  } else {
    throw UsageError(fmt::format("--trajectory {}: use step:, ramp:, triangle:, sine: or csv:", spec));
  }
  return t;
}

// --io replay: the measurements of a recorded log, one a period; the commands go to the log.
class ReplayIo final : public runtime::JointIo {
 public:
  explicit ReplayIo(const std::vector<double>& y) : y_(y) {}
  double read() noexcept override { return k_ < y_.size() ? y_[k_++] : y_.back(); }
  void write(double) noexcept override {}

 private:
  const std::vector<double>& y_;
  std::size_t k_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const std::string tool = "servo-run";
  return app::run_tool(
      tool, "Run a gain file on a joint at its sample rate", argc, argv,
      [&](CLI::App& a) {
        a.add_option("gains", o.gains, "gain file TOML")->required();
        a.add_option("--io", o.io, "I/O backend: sim, udp or replay")->capture_default_str();
        a.add_option("--log-in", o.log_in, "replay: the recorded log whose measurements are replayed");
        a.add_option("--output-col", o.y_col, "replay: the measurement column of --log-in")->capture_default_str();
        a.add_option("--reference-col", o.r_col, "replay: the reference column of --log-in (if absent, --trajectory)")
            ->capture_default_str();
        a.add_option("--bind", o.bind, "udp: where sensor datagrams arrive, ADDR:PORT")->capture_default_str();
        a.add_option("--peer", o.peer, "udp: where commands go, ADDR:PORT (default: the sender of the last sensor packet)");
        a.add_option("--watchdog-periods", o.watchdog_periods, "udp: periods without a valid sensor packet before the safe output")
            ->capture_default_str();
        a.add_option("--plant", o.plant_file, "sim: plant set the joint is simulated from");
        a.add_option("--plant-name", o.plant_name, "sim: which plant of the set (default: the first)");
        a.add_option("--joint", o.joint, "which joint of the gain file (default: the first)");
        a.add_flag("--no-friction", o.no_friction, "sim: no stick-slip friction");
        a.add_option("--coulomb-deflection", o.coulomb_deflection, "sim: friction's Coulomb deflection, with its unit")
            ->capture_default_str();
        a.add_option("--stiction-ratio", o.stiction_ratio, "sim: stiction / Coulomb friction (>= 1)")->capture_default_str();
        a.add_option("--trajectory", o.trajectory, "step:ANGLE, ramp:ANGLE, triangle:ANGLE,FREQ, sine:ANGLE,FREQ, csv:FILE")
            ->capture_default_str();
        a.add_option("--duration", o.duration, "how long, with its unit (20s, 500ms, 2min)")->capture_default_str();
        a.add_flag("--as-fast-as-possible", o.afap, "sim: lockstep, no clock");
        a.add_flag("--realtime", o.realtime, "SCHED_FIFO and mlockall where permitted");
        a.add_option("--log", o.log, "write every period (t, r, y, u, integral, status) to this CSV");
        a.add_option("--svg", o.svg, "with --log: chart the run (reference, position, command) to FILE");
        a.add_flag("--json", o.json, "print the loop statistics as JSON on stdout");
        a.add_flag("-q,--quiet", o.quiet, "no statistics on stderr");
      },
      [&]() -> int {
        if (o.io != "sim" && o.io != "udp" && o.io != "replay")
          throw UsageError(fmt::format("--io {}: use sim, udp or replay", o.io));
        if (!o.svg.empty() && o.log.empty()) throw UsageError("--svg charts the log: give --log FILE too");
        if (o.io == "replay" && o.log_in.empty()) throw UsageError("--io replay needs --log-in FILE");
        if (o.io != "replay" && !o.log_in.empty()) throw UsageError("--log-in is for --io replay");
        if (o.io == "sim" && o.plant_file.empty()) throw UsageError("--io sim needs --plant PLANTS.toml");
        if (o.io == "udp" && (!o.plant_file.empty() || o.afap))
          throw UsageError("--io udp runs against a real peer: --plant and --as-fast-as-possible are for --io sim");
        if (o.watchdog_periods < 1) throw UsageError("--watchdog-periods must be at least 1");
        if (!(o.stiction_ratio >= 1.0)) throw UsageError("--stiction-ratio must be at least 1");
        const double duration = io::parse_duration(o.duration, "--duration");
        if (!(duration > 0.0)) throw UsageError("--duration must be positive");
        const model::GainFile g = io::read_gain_file(o.gains);
        const model::GainFileJoint* j = o.joint.empty() ? &g.joints.front() : g.find(o.joint);
        if (!j) throw UsageError(fmt::format("--joint {:?}: no such joint in {}", o.joint, o.gains));
        if (o.io == "replay" && !o.plant_file.empty()) throw UsageError("--plant is for --io sim");
        const model::PlantSet set = o.io == "sim" ? io::read_plant_set(o.plant_file) : io::parse_plant_set("[[plant]]\nnum = [1.0]\nden = [1.0, 0.0]\n", "(none)");
        const model::Plant* plant = &set.plants.front();
        if (!o.plant_name.empty()) {
          plant = nullptr;
          for (const auto& p : set.plants)
            if (p.name == o.plant_name) plant = &p;
          if (!plant) throw UsageError(fmt::format("--plant-name {:?}: no such plant in {}", o.plant_name, o.plant_file));
        }
        runtime::Trajectory traj = parse_trajectory(o.trajectory);
        std::optional<model::LogTable> replay_log;
        std::unique_ptr<ReplayIo> replay;
        double duration_override = -1.0;
        if (o.io == "replay") {
          replay_log = io::read_log_csv(o.log_in);
          const auto& y = replay_log->get(o.y_col, "--output-col");
          if (const auto* r = replay_log->find(o.r_col)) {
            traj = runtime::Trajectory{};
            traj.kind = runtime::Trajectory::Kind::kTable;
            const double T = 1.0 / j->sample_rate_hz;
            for (std::size_t k = 0; k < r->size(); ++k) {
              traj.t.push_back(static_cast<double>(k) * T);
              traj.r.push_back((*r)[k]);
            }
          }
          replay = std::make_unique<ReplayIo>(y);
          duration_override = static_cast<double>(y.size()) / j->sample_rate_hz;
          o.afap = true;  // a replay has no clock
        }

        sim::JointSimOptions so;
        so.sample_time_s = 1.0 / j->sample_rate_hz;
        so.friction = !o.no_friction;
        so.coulomb_deflection_rad = io::parse_angle(o.coulomb_deflection, "--coulomb-deflection");
        so.stiction_ratio = o.stiction_ratio;
        sim::JointSim joint(plant->tf, so);
        sim::JointSimIo simio(joint);
        std::unique_ptr<runtime::UdpIo> udp;
        if (o.io == "udp") {
          try {
            udp = std::make_unique<runtime::UdpIo>(o.bind, o.peer, o.watchdog_periods);
          } catch (const std::runtime_error& e) {
            throw UsageError(e.what());
          }
        }
        runtime::JointIo& jio = udp      ? static_cast<runtime::JointIo&>(*udp)
                                : replay ? static_cast<runtime::JointIo&>(*replay)
                                         : static_cast<runtime::JointIo&>(simio);
        runtime::ServoComp servo(model::servo_config(*j));

        if (o.realtime) {
          sched_param sp{};
          sp.sched_priority = 80;
          if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp) != 0)
            app::warn(tool, "--realtime: SCHED_FIFO not permitted here; running at normal priority");
          if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0)
            app::warn(tool, std::string("--realtime: mlockall failed: ") + std::strerror(errno));
        }

        // Signals: SIGINT/SIGTERM stop the loop, SIGHUP reloads the gain file; one thread waits
        // for them, every other thread has them blocked.
        sigset_t sigs;
        sigemptyset(&sigs);
        sigaddset(&sigs, SIGINT);
        sigaddset(&sigs, SIGTERM);
        sigaddset(&sigs, SIGHUP);
        pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
        std::atomic<bool> stop{false}, done{false};
        runtime::GainMailbox mailbox;
        std::thread signals([&] {
          while (!done.load()) {
            timespec to{0, 100000000};
            const int s = sigtimedwait(&sigs, nullptr, &to);
            if (s == SIGINT || s == SIGTERM) stop.store(true);
            if (s == SIGHUP) {
              try {
                const model::GainFile ng = io::read_gain_file(o.gains);
                const model::GainFileJoint* nj = o.joint.empty() ? &ng.joints.front() : ng.find(o.joint);
                if (!nj) throw Error("the joint is gone from the gain file");
                if (nj->sample_rate_hz != j->sample_rate_hz) throw Error("the sample rate changed; restart to change it");
                while (!mailbox.publish(model::servo_config(*nj))) std::this_thread::sleep_for(std::chrono::milliseconds(1));
                app::warn(tool, "SIGHUP: gains reloaded");
              } catch (const std::exception& e) {
                app::warn(tool, std::string("SIGHUP: reload refused, the running gains stay: ") + e.what());
              }
            }
          }
        });

        // The log: records leave the loop through the ring, a writer thread formats them.
        std::unique_ptr<runtime::SpscRing<runtime::LogRecord>> ring;
        std::thread writer;
        std::string tmp_path;
        std::FILE* f = nullptr;
        if (!o.log.empty()) {
          ring = std::make_unique<runtime::SpscRing<runtime::LogRecord>>(1 << 16);
          const std::filesystem::path target(o.log);
          tmp_path = (target.has_parent_path() ? target.parent_path() / ("." + target.filename().string() + ".tmp")
                                               : std::filesystem::path("." + target.filename().string() + ".tmp"))
                         .string();
          f = std::fopen(tmp_path.c_str(), "w");
          if (!f) throw Error(fmt::format("{}: cannot write: {}", o.log, std::strerror(errno)));
          std::fputs("t,r,y,u,integral,status\n", f);
          writer = std::thread([&] {
            runtime::LogRecord rec;
            fmt::memory_buffer buf;
            auto drain = [&] {
              while (ring->pop(rec)) {
                fmt::format_to(std::back_inserter(buf), "{},{},{},{},{},{}\n", rec.t, rec.r, rec.y, rec.u,
                               rec.integral, static_cast<int>(rec.status));
                if (buf.size() > (1 << 16)) {
                  std::fwrite(buf.data(), 1, buf.size(), f);
                  buf.clear();
                }
              }
            };
            while (!done.load()) {
              drain();
              std::this_thread::sleep_for(std::chrono::microseconds(200));
            }
            drain();
            std::fwrite(buf.data(), 1, buf.size(), f);
          });
        }

        runtime::ExecutiveOptions eo;
        eo.sample_time_s = so.sample_time_s;
        eo.periods = static_cast<long>(std::llround((duration_override > 0 ? duration_override : duration) / so.sample_time_s));
        eo.lockstep = o.afap;
        runtime::Executive exec(eo);
        const runtime::LoopStats st = exec.run(servo, jio, traj, ring.get(), &mailbox, stop);
        done.store(true);
        if (writer.joinable()) writer.join();
        signals.join();
        pthread_sigmask(SIG_UNBLOCK, &sigs, nullptr);
        if (f) {
          const bool ok = std::fclose(f) == 0;
          if (!ok || std::rename(tmp_path.c_str(), o.log.c_str()) != 0) {
            std::remove(tmp_path.c_str());
            throw Error(fmt::format("{}: cannot write the log", o.log));
          }
          if (!o.svg.empty())
            io::write_file_atomically(o.svg, report::run_log_svg(io::read_log_csv(o.log), "servo-run: " + o.trajectory));
        }
        const std::size_t dropped = ring ? ring->dropped() : 0;
        std::string stats = fmt::format(
            "{} periods in {:.3f} s ({:.3g} periods/s){}; overruns {}, faults {}, reloads {}, log dropped {}; "
            "jitter p50 {:.1f} us, p99 {:.1f} us, max {:.1f} us",
            st.periods, st.wall_time_s, st.periods / std::max(st.wall_time_s, 1e-9), o.afap ? " lockstep" : "",
            st.overruns, st.faults, st.reloads, dropped, st.jitter_p50_us, st.jitter_p99_us, st.jitter_max_us);
        std::string udp_json = "null";
        if (udp) {
          const auto& c = udp->counters();
          stats += fmt::format("; udp valid {}, malformed {}, duplicate {}, late {}, lost {}, starved periods {}", c.valid,
                               c.malformed, c.duplicate, c.late, c.lost, c.starved_periods);
          udp_json = fmt::format("{{\"valid\": {}, \"malformed\": {}, \"duplicate\": {}, \"late\": {}, \"lost\": {}, "
                                 "\"starved_periods\": {}, \"commands_sent\": {}}}",
                                 c.valid, c.malformed, c.duplicate, c.late, c.lost, c.starved_periods, c.commands_sent);
        }
        if (!o.quiet) app::warn(tool, stats);
        if (o.json)
          app::emit("", fmt::format("{{\"periods\": {}, \"duration_s\": {}, \"wall_time_s\": {}, \"lockstep\": {}, "
                                    "\"overruns\": {}, \"faults\": {}, \"reloads\": {}, \"log_dropped\": {}, "
                                    "\"jitter_us\": {{\"p50\": {}, \"p99\": {}, \"max\": {}}}, "
                                    "\"final_position_rad\": {}, \"stopped_by_signal\": {}, \"udp\": {}}}\n",
                                    st.periods, st.periods * so.sample_time_s, st.wall_time_s, o.afap ? "true" : "false",
                                    st.overruns, st.faults, st.reloads, dropped, st.jitter_p50_us, st.jitter_p99_us,
                                    st.jitter_max_us, udp ? std::string("null") : fmt::format("{}", joint.joint_position()),
                                    stop.load() ? "true" : "false", udp_json));
        return app::kOk;
      });
}
