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
#include <fmt/format.h>
#include <thread>

#include "common/tool.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/log_mat.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/report/run_report.hpp"
#include "loopsmith/io/trajectory_spec.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/session/servo_session.hpp"
#include "loopsmith/sim/joint_sim.hpp"
#include "loopsmith/sim/replay_io.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::string gains;
  std::string io = "sim";
  std::string plant_file, plant_name, joint;
  bool no_friction = false;
  bool exact_io = false;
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

}  // namespace

int main(int argc, char** argv) {
  Options o;
  const std::string tool = "servo-run";
  CLI::App* ap = nullptr;
  return app::run_tool(
      tool, "Run a gain file on a joint at its sample rate", argc, argv,
      [&](CLI::App& a) {
        ap = &a;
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
        a.add_flag("--exact-io", o.exact_io,
                   "sim: no DAC rounding and no resolver quantization (the linear loop, for checking against a model)");
        a.add_option("--coulomb-deflection", o.coulomb_deflection, "sim: friction's Coulomb deflection, with its unit")
            ->capture_default_str();
        a.add_option("--stiction-ratio", o.stiction_ratio, "sim: stiction / Coulomb friction (>= 1)")->capture_default_str();
        a.add_option("--trajectory", o.trajectory, "step:ANGLE, ramp:RATE, triangle:ANGLE,FREQ, sine:ANGLE,FREQ, csv:FILE")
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
        if (o.io == "replay" && !o.plant_file.empty()) throw UsageError("--plant is for --io sim");
        if (o.io != "sim" && o.exact_io) throw UsageError("--exact-io is for --io sim");
        if (o.watchdog_periods < 1) throw UsageError("--watchdog-periods must be at least 1");
        if (!(o.stiction_ratio >= 1.0)) throw UsageError("--stiction-ratio must be at least 1");
        session::ServoRunOptions ro;
        ro.duration_s = io::parse_duration(o.duration, "--duration");
        ro.lockstep = o.afap;
        ro.log_path = o.log;
        const model::GainFile g = io::read_gain_file(o.gains);
        const model::GainFileJoint* j = o.joint.empty() ? &g.joints.front() : g.find(o.joint);
        if (!j) throw UsageError(fmt::format("--joint {:?}: no such joint in {}", o.joint, o.gains));
        const double T = 1.0 / j->sample_rate_hz;
        runtime::Trajectory traj = io::parse_trajectory(o.trajectory, "--trajectory");

        // The backend.
        std::unique_ptr<sim::JointSim> joint;
        std::unique_ptr<runtime::JointIo> backend;
        std::unique_ptr<runtime::UdpIo> udp;
        const sim::ReplayIo* replay_io = nullptr;
        if (o.io == "sim") {
          const model::PlantSet set = io::read_plant_set(o.plant_file);
          const model::Plant* plant = &model::pick_plant(set, o.plant_name);
          model::require_strictly_proper(*plant, o.plant_file);
          sim::JointSimOptions so;
          so.sample_time_s = T;
          so.friction = !o.no_friction;
          if (o.exact_io) {
            so.quantize_command = false;  // still clipped at the DAC's range
            so.resolver_count_rad = 0.0;
          }
          so.coulomb_deflection_rad = io::parse_angle(o.coulomb_deflection, "--coulomb-deflection");
          so.stiction_ratio = o.stiction_ratio;
          so.input_delay_s = plant->delay_s;
          joint = std::make_unique<sim::JointSim>(plant->tf, so);
          backend = std::make_unique<sim::JointSimIo>(*joint);
        } else if (o.io == "replay") {
          auto replay = sim::load_replay(io::read_log(o.log_in), o.y_col, o.r_col, T);
          if (replay.reference) traj = std::move(*replay.reference);
          // A replay runs the log's length; a --duration asks for a part of it, never for more
          // (the periods past the end would all read the last measurement).
          if (ap->count("--duration") > 0) {
            if (ro.duration_s > replay.duration_s * (1.0 + 1e-9))
              throw UsageError(fmt::format("--duration {} is longer than the replayed log {} ({:g} s at {:g} Hz)",
                                           o.duration, o.log_in, replay.duration_s, j->sample_rate_hz));
          } else {
            ro.duration_s = replay.duration_s;
          }
          ro.lockstep = true;  // a replay has no clock
          auto r = std::make_unique<sim::ReplayIo>(std::move(replay.y));
          replay_io = r.get();
          backend = std::move(r);
        } else {
          udp = std::make_unique<runtime::UdpIo>(o.bind, o.peer, o.watchdog_periods);
        }
        runtime::JointIo& jio = udp ? static_cast<runtime::JointIo&>(*udp) : *backend;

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
        report::RunSummary sum;
        try {
          sum.run = session::run_servo(*j, jio, traj, ro, &mailbox, stop);
        } catch (...) {
          done.store(true);
          signals.join();
          throw;
        }
        done.store(true);
        signals.join();
        pthread_sigmask(SIG_UNBLOCK, &sigs, nullptr);
        if (!o.svg.empty())
          io::write_file_atomically(o.svg, report::run_log_svg(io::read_log_csv(o.log), "servo-run: " + o.trajectory));
        sum.lockstep = ro.lockstep;
        sum.stopped_by_signal = stop.load();
        if (joint) sum.final_position_rad = joint->joint_position();
        if (replay_io) sum.final_position_rad = replay_io->last_read();
        sum.udp = udp ? &udp->counters() : nullptr;
        if (!o.quiet) app::warn(tool, report::run_stats_line(sum));
        if (o.json) app::emit("", report::run_stats_json(sum));
        return app::kOk;
      },
      {{"ServoRunOptions::duration_s", "--duration"},
       {"Replay::measurement_column", "--output-col"},
       {"UdpIo::bind", "--bind"},
       {"UdpIo::peer", "--peer"}});
}
