// servo-run: runs a gain file's joints, every one in one loop, at its sample rate (man/servo-run.1).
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

#include "common/titan_setup.hpp"
#include "common/tool.hpp"
#include "loopsmith/error.hpp"
#include "loopsmith/io/atomic_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/log_csv.hpp"
#include "loopsmith/io/log_mat.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/io/trajectory_spec.hpp"
#include "loopsmith/io/units.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/model/plant.hpp"
#include "loopsmith/report/run_report.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/runtime/udp_io.hpp"
#include "loopsmith/session/arm_backends.hpp"
#include "loopsmith/session/servo_session.hpp"
#include "loopsmith/sim/arm_sim.hpp"
#include "loopsmith/sim/fine_motion.hpp"
#include "loopsmith/sim/replay_io.hpp"

namespace {

using namespace loopsmith;

struct Options {
  std::string gains;
  std::string io = "sim";
  std::string plant_file, plant_name, task;
  std::vector<std::string> joints, plant_for;
  std::uint64_t seed = 1;
  bool no_friction = false;
  bool exact_io = false;
  std::string coulomb_deflection = "1mrad";
  double stiction_ratio = 1.5;
  std::vector<std::string> trajectory{"step:5deg"};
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
      tool, "Run a gain file's joints in one loop at its sample rate", argc, argv,
      [&](CLI::App& a) {
        ap = &a;
        a.add_option("gains", o.gains, "gain file TOML (servo or base-sensor)")->required();
        a.add_option("--io", o.io, "I/O backend: sim, udp or replay")->capture_default_str();
        a.add_option("--joints,--joint", o.joints, "which joints of the gain file, comma separated (default: every one)")
            ->delimiter(',');
        a.add_option("--log-in", o.log_in, "replay: the recorded log whose measurements are replayed");
        a.add_option("--output-col", o.y_col, "replay, one joint: the measurement column of --log-in")->capture_default_str();
        a.add_option("--reference-col", o.r_col, "replay, one joint: the reference column of --log-in (if absent, --trajectory)")
            ->capture_default_str();
        a.add_option("--bind", o.bind, "udp: where sensor datagrams arrive, ADDR:PORT")->capture_default_str();
        a.add_option("--peer", o.peer, "udp: where commands go, ADDR:PORT (default: the sender of the last sensor packet)");
        a.add_option("--watchdog-periods", o.watchdog_periods, "udp: periods without a valid sensor packet before the safe output")
            ->capture_default_str();
        a.add_option("--plant", o.plant_file, "sim: plant set the joints are simulated from");
        a.add_option("--plant-name", o.plant_name, "sim: which plant of the set, for every joint");
        a.add_option("--plant-for", o.plant_for, "sim: JOINT=PLANT, that joint's plant (repeatable)");
        a.add_flag("--no-friction", o.no_friction, "sim: no stick-slip friction");
        a.add_flag("--exact-io", o.exact_io,
                   "sim: no DAC rounding and no resolver quantization (the linear loop, for checking against a model)");
        a.add_option("--coulomb-deflection", o.coulomb_deflection, "sim: friction's Coulomb deflection, with its unit")
            ->capture_default_str();
        a.add_option("--stiction-ratio", o.stiction_ratio, "sim: stiction / Coulomb friction (>= 1)")->capture_default_str();
        a.add_option("--task", o.task, "base-sensor gains: the paper's task as the reference (triangle-1.5, triangle-0.5, "
                                       "sine, sine-payload, circle)");
        a.add_option("--seed", o.seed, "sim, base-sensor gains: seed of the base sensor's noise")->capture_default_str();
        a.add_option("--trajectory", o.trajectory,
                     "[JOINT=]step:ANGLE, ramp:RATE, triangle:ANGLE,FREQ, sine:ANGLE,FREQ, csv:FILE (repeatable)")
            ->capture_default_str();
        a.add_option("--duration", o.duration, "how long, with its unit (20s, 500ms, 2min)")->capture_default_str();
        a.add_flag("--as-fast-as-possible", o.afap, "sim: lockstep, no clock");
        a.add_flag("--realtime", o.realtime, "SCHED_FIFO and mlockall where permitted");
        a.add_option("--log", o.log, "write every period (t, r, y, u, integral, status per joint) to this CSV");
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
        if (o.io == "udp" && (!o.plant_file.empty() || o.afap))
          throw UsageError("--io udp runs against a real peer: --plant and --as-fast-as-possible are for --io sim");
        if (o.io == "replay" && !o.plant_file.empty()) throw UsageError("--plant is for --io sim");
        if (o.io != "sim" && o.exact_io) throw UsageError("--exact-io is for --io sim");
        if (o.io != "sim" && (!o.plant_for.empty() || !o.plant_name.empty()))
          throw UsageError("--plant-name and --plant-for are for --io sim");
        if (o.watchdog_periods < 1) throw UsageError("--watchdog-periods must be at least 1");
        if (!(o.stiction_ratio >= 1.0)) throw UsageError("--stiction-ratio must be at least 1");
        session::ServoRunOptions ro;
        ro.duration_s = io::parse_duration(o.duration, "--duration");
        ro.lockstep = o.afap;
        ro.log_path = o.log;

        // What runs: the servo joints of a gain file, or a base-sensor gain file's three.
        const io::RunnableGains gains = io::read_runnable_gains(o.gains);
        session::ArmSpec spec;
        if (gains.servo && gains.base_sensor) {
          if (!o.task.empty()) throw UsageError("--task sets the three base-sensor joints' references alone; this arm has servo "
                                                "joints too: give every joint's --trajectory");
          spec = session::arm_spec(*gains.servo, *gains.base_sensor, o.joints, o.gains, "--joints");
        } else if (gains.servo) {
          if (!o.task.empty()) throw UsageError("--task is for base-sensor gain files; a servo joint takes --trajectory");
          spec = session::arm_spec(*gains.servo, o.joints, o.gains, "--joints");
        } else {
          if (!o.joints.empty()) throw UsageError("--joints: a base-sensor gain file's three joints run together");
          spec = session::arm_spec(*gains.base_sensor);
        }
        if (spec.base_sensor && o.io == "replay")
          throw UsageError("--io replay replays servo joints; base-sensor joints also need the base wrench, which the "
                           "log does not keep");
        const std::vector<std::string> names = spec.names();
        const double T = spec.sample_time_s;
        const bool single = names.size() == 1;
        if (!single && (ap->count("--output-col") || ap->count("--reference-col")))
          throw UsageError("--output-col and --reference-col name one joint's columns; several joints replay y_<joint>, r_<joint>");

        // The references.
        std::vector<runtime::Trajectory> refs;
        sim::FineMotionSetup setup;  // the simulated Titan II (base-sensor gains), as tune-basesensor builds it
        setup.arm.seed = o.seed;
        std::optional<sim::FineMotionTask> task;
        if (spec.base_sensor) {
          setup.arm.control_period_s = T;  // the simulated Titan II runs at the loop's period (7 ms as tuned)
          if (!o.task.empty()) {
            if (ap->count("--trajectory")) throw UsageError("--task and --trajectory both set the references: give one");
            task = sim::task_by_id(o.task);
            setup.arm.payload_n = task->payload_n;
          } else if (!ap->count("--trajectory")) {
            throw UsageError("a base-sensor gain file needs its references: --task NAME (the paper's tasks) or "
                             "--trajectory joint1=...,joint2=...,joint3=... (absolute angles)");
          }
        }
        if (!o.plant_file.empty() && spec.base_sensor) app::set_titan_plant(setup, o.plant_file, o.plant_name);
        if (task) {
          refs = sim::task_trajectories(setup, *task);
          if (!ap->count("--duration")) ro.duration_s = static_cast<double>(refs[0].t.size()) * T;
        } else {
          refs = io::parse_joint_trajectories(o.trajectory, names, "--trajectory");
        }

        // The backend.
        std::unique_ptr<session::SimulatedArm> simulated;
        std::unique_ptr<runtime::ArmIo> backend;
        sim::ReplayIo* replay_io = nullptr;
        runtime::UdpIo* udp = nullptr;
        runtime::ArmIo* arm_io = nullptr;
        if (o.io == "sim") {
          if (spec.servo.size() > 0 && o.plant_file.empty()) throw UsageError("--io sim needs --plant PLANTS.toml");
          session::SimulatedArmOptions so;
          so.plant_name = o.plant_name;
          for (const auto& v : o.plant_for) {
            const io::JointValue jv = io::split_joint_value(v, names, false);
            if (jv.joint.empty()) throw UsageError(fmt::format("--plant-for {}: write JOINT=PLANT", v));
            so.plant_for[jv.joint] = jv.value;
          }
          so.friction = !o.no_friction;
          so.exact_io = o.exact_io;
          so.coulomb_deflection_rad = io::parse_angle(o.coulomb_deflection, "--coulomb-deflection");
          so.stiction_ratio = o.stiction_ratio;
          // A plant's [plant.friction] is the joint's (fit-plant --friction): the flags override it.
          so.plant_friction = !ap->count("--coulomb-deflection") && !ap->count("--stiction-ratio");
          so.titan = setup;
          std::optional<model::PlantSet> set;
          if (!spec.servo.empty()) set = io::read_plant_set(o.plant_file);
          simulated = std::make_unique<session::SimulatedArm>(spec, set ? &*set : nullptr, refs, so);
          arm_io = &simulated->io();
        } else if (o.io == "replay") {
          auto replay = session::load_arm_replay(spec, io::read_log(o.log_in), o.y_col, o.r_col);
          for (std::size_t i = 0; i < names.size(); ++i)
            if (replay.reference[i]) refs[i] = std::move(*replay.reference[i]);
          // A replay runs the log's length; a --duration asks for a part of it, never for more
          // (the periods past the end would all read the last measurement).
          if (ap->count("--duration") > 0) {
            if (ro.duration_s > replay.duration_s * (1.0 + 1e-9))
              throw UsageError(fmt::format("--duration {} is longer than the replayed log {} ({:g} s at {:g} Hz)",
                                           o.duration, o.log_in, replay.duration_s, 1.0 / T));
          } else {
            ro.duration_s = replay.duration_s;
          }
          ro.lockstep = true;  // a replay has no clock
          auto r = std::make_unique<sim::ReplayIo>(std::move(replay.y));
          replay_io = r.get();
          backend = std::move(r);
          arm_io = backend.get();
        } else {
          auto u = std::make_unique<runtime::UdpIo>(o.bind, o.peer, o.watchdog_periods, names.size(),
                                                    spec.base_sensor.has_value());
          udp = u.get();
          backend = std::move(u);
          arm_io = backend.get();
        }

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
                if (!spec.base_sensor || !spec.servo.empty()) {
                  const runtime::ArmGains next = session::reload_gains(spec, io::read_gain_file(o.gains));
                  while (!mailbox.publish(next)) std::this_thread::sleep_for(std::chrono::milliseconds(1));
                  app::warn(tool, "SIGHUP: gains reloaded");
                } else {
                  throw Error("a base-sensor gain file is not reloaded; restart to change it");
                }
              } catch (const std::exception& e) {
                app::warn(tool, std::string("SIGHUP: reload refused, the running gains stay: ") + e.what());
              }
            }
          }
        });
        report::RunSummary sum;
        try {
          sum.run = session::run_servo(spec, *arm_io, refs, ro, &mailbox, stop);
        } catch (...) {
          done.store(true);
          signals.join();
          throw;
        }
        done.store(true);
        signals.join();
        pthread_sigmask(SIG_UNBLOCK, &sigs, nullptr);
        if (!o.svg.empty()) {
          std::string title = "servo-run:";
          for (const auto& t : o.trajectory) title += " " + t;
          if (task) title = "servo-run: task " + o.task;
          io::write_file_atomically(o.svg, report::run_log_svg(io::read_log_csv(o.log), names, title));
        }
        sum.lockstep = ro.lockstep;
        sum.stopped_by_signal = stop.load();
        for (std::size_t i = 0; i < names.size(); ++i) {
          report::JointSummary js;
          if (simulated) {
            js.simulated_by = simulated->simulated_by()[i];
            js.final_position_rad = simulated->io().true_position(i);
            js.true_tracking = simulated->io().true_tracking(i);
          }
          if (replay_io) js.final_position_rad = replay_io->last_read(i);
          sum.joints.push_back(js);
        }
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
