// The arm's loop (runtime::ArmLoop in runtime::Executive) on simulated joints: every joint of a
// six-joint arm runs exactly as it runs alone; a fault takes the arm (or only the joint) to its
// safe state in the same period; a resolver read in counts is unwrapped through its rollover
// as the continuous angle would be read; a DAC of other bits with a command scale moves a joint
// that whole 12-bit counts would stall.
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <numbers>
#include <tuple>
#include <vector>

#include "loopsmith/error.hpp"
#include "loopsmith/io/compensator_file.hpp"
#include "loopsmith/io/gain_file.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/model/gains.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/sim/arm_sim.hpp"
#include "test_util.hpp"

using namespace loopsmith;

namespace {

constexpr double kT = 1.0 / 120.0;
constexpr double kPi = std::numbers::pi;

runtime::ServoCompConfig eq1_config() {
  const auto comp = io::read_compensator(test::data_path("titan2/eq1_compensator.toml"));
  return model::to_servo_config(model::discretize(comp, kT, {}), 2047.0, 1000.0, 0.0);
}

runtime::Trajectory trajectory(int i) {
  runtime::Trajectory t;
  switch (i % 3) {
    case 0: t.amplitude_rad = (1.0 + i) * kPi / 180.0; break;  // steps of 1, 4 deg
    case 1: t.kind = runtime::Trajectory::Kind::kSine, t.amplitude_rad = 0.03, t.frequency_hz = 0.2 + 0.1 * i; break;
    default: t.kind = runtime::Trajectory::Kind::kRamp, t.rate_rad_s = 0.01 * i; break;
  }
  return t;
}

// Records per joint, in period order.
using Logs = std::vector<std::vector<runtime::LogRecord>>;

Logs drain(runtime::SpscRing<runtime::LogRecord>& ring, std::size_t joints) {
  Logs out(joints);
  runtime::LogRecord r;
  while (ring.pop(r)) out[r.joint].push_back(r);
  return out;
}

// Wraps an arm's I/O: joint `joint`'s reading becomes NaN from period `at` on.
class CorruptIo final : public runtime::ArmIo {
 public:
  CorruptIo(runtime::ArmIo& io, std::size_t joint, long at) : io_(io), joint_(joint), at_(at) {}
  void read(runtime::ArmReading& in) noexcept override {
    io_.read(in);
    if (k_++ >= at_) in.position[joint_] = std::nan("");
  }
  void write(const std::array<double, runtime::kMaxJoints>& u) noexcept override { io_.write(u); }

 private:
  runtime::ArmIo& io_;
  std::size_t joint_;
  long at_, k_ = 0;
};

struct SixJointRun {
  Logs logs;
  runtime::LoopStats stats;
};

// Six joints, Table 1's plants in turn, friction, DAC and resolver as the rig has them.
SixJointRun run_six(long periods, runtime::FaultPolicy policy, long fault_at = -1, std::size_t fault_joint = 2) {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  std::vector<std::unique_ptr<sim::JointSim>> sims;
  std::vector<runtime::Trajectory> refs;
  for (int i = 0; i < 6; ++i) refs.push_back(trajectory(i));
  std::vector<sim::ArmSimJoint> sj;
  runtime::ArmLoop arm(policy);
  for (std::size_t i = 0; i < 6; ++i) {
    sim::JointSimOptions so;
    so.sample_time_s = kT;
    so.stiction_ratio = 1.5 + static_cast<double>(i);
    sims.push_back(std::make_unique<sim::JointSim>(set.plants[i % set.plants.size()].tf, so));
    sj.push_back({sims.back().get(), 0, &refs[i]});
    arm.add_servo(eq1_config(), {}, refs[i]);
  }
  sim::ArmSimIo sim_io(sj, nullptr, 0, kT);
  CorruptIo bad(sim_io, fault_joint, fault_at < 0 ? periods + 1 : fault_at);
  runtime::SpscRing<runtime::LogRecord> ring(static_cast<std::size_t>(periods) * 6 + 10);
  runtime::Executive ex({kT, periods, true});
  const std::atomic<bool> stop{false};
  SixJointRun r;
  r.stats = ex.run(arm, bad, &ring, nullptr, stop);
  r.logs = drain(ring, 6);
  return r;
}

// One joint alone, as the six-joint arm's joint i.
std::vector<runtime::LogRecord> run_one(std::size_t i, long periods) {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  sim::JointSimOptions so;
  so.sample_time_s = kT;
  so.stiction_ratio = 1.5 + static_cast<double>(i);
  sim::JointSim joint(set.plants[i % set.plants.size()].tf, so);
  const runtime::Trajectory ref = trajectory(static_cast<int>(i));
  sim::ArmSimIo io({{&joint, 0, &ref}}, nullptr, 0, kT);
  runtime::ArmLoop arm;
  arm.add_servo(eq1_config(), {}, ref);
  runtime::SpscRing<runtime::LogRecord> ring(static_cast<std::size_t>(periods) + 10);
  runtime::Executive ex({kT, periods, true});
  const std::atomic<bool> stop{false};
  ex.run(arm, io, &ring, nullptr, stop);
  return drain(ring, 1)[0];
}

}  // namespace

TEST_CASE("arm: six joints in one loop run as each runs alone") {
  const long n = 2400;  // 20 s
  const SixJointRun six = run_six(n, runtime::FaultPolicy::kArm);
  CHECK(six.stats.faults == 0);
  CHECK(six.stats.n_joints == 6);
  for (std::size_t i = 0; i < 6; ++i) {
    INFO("joint " << i);
    const auto one = run_one(i, n);
    REQUIRE(one.size() == static_cast<std::size_t>(n));
    REQUIRE(six.logs[i].size() == one.size());
    double worst = 0.0, moved = 0.0;
    for (std::size_t k = 0; k < one.size(); ++k) {
      worst = std::max({worst, std::abs(six.logs[i][k].y - one[k].y), std::abs(six.logs[i][k].u - one[k].u) * 1e-4});
      moved = std::max(moved, std::abs(one[k].y));
    }
    CHECK(worst <= 1e-9 * std::max(moved, 1e-3));
    CHECK(moved > 1e-3);  // every joint moved
  }
}

TEST_CASE("arm: a fault takes the arm to its safe state in that period, or only the joint") {
  const long n = 600, at = 200;
  const SixJointRun clean = run_six(n, runtime::FaultPolicy::kArm);
  SECTION("arm policy: every joint commands 0 from the fault's period on") {
    const SixJointRun r = run_six(n, runtime::FaultPolicy::kArm, at, 2);
    CHECK(r.stats.arm_fault_period == at);
    for (std::size_t i = 0; i < 6; ++i) {
      INFO("joint " << i);
      for (long k = 0; k < at; ++k) CHECK(r.logs[i][static_cast<std::size_t>(k)].u == clean.logs[i][static_cast<std::size_t>(k)].u);
      bool all_safe = true;
      for (long k = at; k < n; ++k) {
        const auto& rec = r.logs[i][static_cast<std::size_t>(k)];
        all_safe = all_safe && rec.u == 0.0 && rec.status == 3;
      }
      CHECK(all_safe);
      CHECK(r.stats.joint[i].fault_periods == n - at);
      // The joint was commanding something just before: the stop is real.
      CHECK(clean.logs[i][static_cast<std::size_t>(at)].u != 0.0);
    }
  }
  SECTION("joint policy: only the faulted joint stops; the others run as if nothing happened") {
    const SixJointRun r = run_six(n, runtime::FaultPolicy::kJoint, at, 2);
    CHECK(r.stats.arm_fault_period == -1);
    for (std::size_t i = 0; i < 6; ++i) {
      INFO("joint " << i);
      bool same = true, safe = true;
      for (long k = 0; k < n; ++k) {
        const auto& rec = r.logs[i][static_cast<std::size_t>(k)];
        if (i == 2 && k >= at) safe = safe && rec.u == 0.0 && rec.status == 3;
        else same = same && rec.u == clean.logs[i][static_cast<std::size_t>(k)].u;
      }
      CHECK(same);
      CHECK(safe);
    }
    CHECK(r.stats.joint[2].fault_periods == n - at);
    CHECK(r.stats.joint[0].fault_periods == 0);
  }
}

namespace {

// A 12-bit resolver's count as a naive runtime would read it: signed, -2048..2047, times 2 pi/4096,
// no unwrapping.
class NaiveAngleIo final : public runtime::ArmIo {
 public:
  explicit NaiveAngleIo(runtime::ArmIo& counts) : io_(counts) {}
  void read(runtime::ArmReading& in) noexcept override {
    io_.read(in);
    const double c = in.position[0];
    in.position[0] = (c >= 2048.0 ? c - 4096.0 : c) * (2.0 * kPi / 4096.0);
  }
  void write(const std::array<double, runtime::kMaxJoints>& u) noexcept override { io_.write(u); }

 private:
  runtime::ArmIo& io_;
};

// Plant 1 under Eq. 1 tracking a ramp of 1 rad/s for 6 s (through +pi at 3.1 s), friction off.
// counts: the I/O gives the resolver's raw counts (the loop unwraps them); naive: the counts
// as a signed angle; otherwise the quantized continuous angle.
std::vector<runtime::LogRecord> ramp_run(bool counts, bool naive) {
  const auto set = io::read_plant_set(test::data_path("titan2/elbow_plants.toml"));
  sim::JointSimOptions so;
  so.sample_time_s = kT;
  so.friction = false;
  sim::JointSim joint(set.plants[0].tf, so);
  runtime::Trajectory ref;
  ref.kind = runtime::Trajectory::Kind::kRamp;
  ref.rate_rad_s = 1.0;
  sim::ArmSimIo io({{&joint, counts ? 12 : 0, &ref}}, nullptr, 0, kT);
  NaiveAngleIo naive_io(io);
  runtime::ArmLoop arm;
  runtime::JointLoopConfig lc;
  lc.range = {-10.0, 10.0};
  lc.resolver_bits = counts && !naive ? 12 : 0;
  arm.add_servo(eq1_config(), lc, ref);
  const long n = 720;
  runtime::SpscRing<runtime::LogRecord> ring(static_cast<std::size_t>(n) + 10);
  runtime::Executive ex({kT, n, true});
  const std::atomic<bool> stop{false};
  ex.run(arm, naive ? static_cast<runtime::ArmIo&>(naive_io) : io, &ring, nullptr, stop);
  return drain(ring, 1)[0];
}

}  // namespace

TEST_CASE("arm: a resolver in counts is unwrapped through its rollover") {
  const auto angle = ramp_run(false, false);  // the reference: the continuous angle, quantized
  const auto counts = ramp_run(true, false);
  const auto naive = ramp_run(true, true);
  REQUIRE(angle.size() == counts.size());
  REQUIRE(angle.back().y > kPi + 2.0);  // the joint went through the wrap at +pi
  double worst = 0.0, naive_worst = 0.0;
  for (std::size_t k = 0; k < angle.size(); ++k) {
    worst = std::max(worst, std::abs(counts[k].y - angle[k].y) + std::abs(counts[k].u - angle[k].u));
    naive_worst = std::max(naive_worst, std::abs(naive[k].y - angle[k].y));
  }
  CHECK(worst == 0.0);  // the same counts times the same 2 pi/4096: exact
  CHECK(naive_worst > 6.0);  // without unwrapping the reading jumps a whole turn at the wrap
  for (const auto& r : counts) CHECK(r.status != 3);
}

TEST_CASE("arm: a resolver step of a quarter turn or more in one period is a fault in that period") {
  struct Jump final : runtime::ArmIo {
    long k = 0;
    void read(runtime::ArmReading& in) noexcept override {
      in.position[0] = k < 10 ? 4090.0 : (k < 20 ? 5.0 : 5.0 + 1024.0);  // 11 counts over the wrap, then 1024
      ++k;
    }
    void write(const std::array<double, runtime::kMaxJoints>&) noexcept override {}
  } io;
  runtime::Trajectory ref;
  runtime::ArmLoop arm;
  runtime::JointLoopConfig lc;
  lc.resolver_bits = 12;
  arm.add_servo(eq1_config(), lc, ref);
  runtime::SpscRing<runtime::LogRecord> ring(100);
  runtime::Executive ex({kT, 30, true});
  const std::atomic<bool> stop{false};
  ex.run(arm, io, &ring, nullptr, stop);
  const auto log = drain(ring, 1)[0];
  REQUIRE(log.size() == 30);
  CHECK(log[0].y == Approx(-6.0 * 2.0 * kPi / 4096.0));  // 4090 read as -6 counts
  CHECK(log[10].y == Approx(5.0 * 2.0 * kPi / 4096.0));  // +11 counts across the wrap
  for (int k = 0; k < 20; ++k) CHECK(log[static_cast<std::size_t>(k)].status != 3);
  CHECK(log[20].status == 3);
  CHECK(log[20].u == 0.0);
  CHECK(arm.servo(0).fault() == runtime::ServoFault::kResolverStep);
}

namespace {

// A one-joint gain file of a proportional 5 /rad, with [arm] and [joint.runtime] lines added.
std::string gain_file_text(const std::string& arm, const std::string& runtime, const std::string& output_limit = "2047") {
  return "format = \"loopsmith-gains\"\nversion = 1\n" + arm +
         "\n[[joint]]\nname = \"j\"\nsample_rate_hz = 120\n[joint.compensator]\nnum = [5.0]\nden = [1.0]\n"
         "[joint.discrete]\nmethod = \"tustin\"\nsections = [[5.0, 0.0, 0.0, 0.0, 0.0]]\n[joint.runtime]\n"
         "output_limit_counts = " + output_limit + "\nintegral_limit_counts = 0\n" + runtime + "\n";
}

}  // namespace

TEST_CASE("arm: a DAC of other bits with a command scale moves a joint that whole 12-bit counts stall") {
  // A DC motor identified in rad/V, 2/(s (0.05 s + 1)), under a proportional 5 V/rad: a 0.02 rad
  // step asks 0.1 V. Through a 16-bit DAC over +-10 V (3276.7 counts/V) that is 327.67 counts;
  // read as counts of a 12-bit DAC it rounds to 0 and the motor never moves.
  const std::string text = gain_file_text("", "dac_bits = 16\ncounts_per_unit = 3276.7", "32767");
  const lti::TransferFunction motor(lti::Polynomial{2.0}, lti::Polynomial{0.0, 1.0, 0.05});
  auto run = [&](const model::GainFileJoint& j) {
    sim::JointSimOptions so;
    so.sample_time_s = kT;
    so.friction = false;
    so.dac_bits = j.dac_bits;
    so.counts_per_unit = j.counts_per_unit;
    sim::JointSim joint(motor, so);
    runtime::Trajectory ref;
    ref.amplitude_rad = 0.02;
    sim::ArmSimIo io({{&joint, 0, &ref}}, nullptr, 0, kT);
    runtime::ArmLoop arm;
    arm.add_servo(model::servo_config(j), model::loop_config(j), ref);
    runtime::SpscRing<runtime::LogRecord> ring(1000);
    runtime::Executive ex({kT, 600, true});
    const std::atomic<bool> stop{false};
    ex.run(arm, io, &ring, nullptr, stop);
    return std::pair{drain(ring, 1)[0], joint.joint_position()};
  };
  const model::GainFileJoint scaled = io::parse_gain_file(text, "motor.toml").joints[0];
  REQUIRE(scaled.dac_bits == 16);
  REQUIRE(scaled.counts_per_unit == 3276.7);
  const auto [log, final_rad] = run(scaled);
  CHECK(log[0].u == Approx(3276.7 * 5.0 * 0.02).epsilon(1e-14));  // by hand: counts/V x V/rad x rad
  // P control of a type-1 plant: at rest within a resolver count and a DAC count of the step.
  const double count = 2.0 * kPi / 4096.0;
  CHECK(std::abs(final_rad - 0.02) <= count + 1.0 / (3276.7 * 5.0));
  // Without the scale (the same file read as 12-bit counts), the command rounds to 0: a stall.
  model::GainFileJoint unscaled = scaled;
  unscaled.dac_bits = 12;
  unscaled.counts_per_unit = 1.0;
  unscaled.output_limit_counts = 2047.0;
  const auto [log0, final0] = run(unscaled);
  CHECK(log0[0].u == Approx(0.1));
  CHECK(final0 == 0.0);
}

TEST_CASE("gain file: the arm's policy and the rig's details, read exactly or refused") {
  auto parse = [&](const std::string& arm, const std::string& rt) { return io::parse_gain_file(gain_file_text(arm, rt), "g.toml"); };
  const auto d = parse("", "");
  CHECK(d.fault_policy == runtime::FaultPolicy::kArm);  // absent: the whole arm stops
  CHECK(d.joints[0].dac_bits == 12);
  CHECK(d.joints[0].counts_per_unit == 1.0);
  CHECK(d.joints[0].resolver_bits == 0);
  const auto g = parse("[arm]\nfault_policy = \"joint\"", "resolver_bits = 16\nposition_min_rad = -100.0\nposition_max_rad = 100.0");
  CHECK(g.fault_policy == runtime::FaultPolicy::kJoint);
  CHECK(g.joints[0].resolver_bits == 16);
  CHECK(model::loop_config(g.joints[0]).range.position_max_rad == 100.0);
  // Written back, read back the same.
  const auto g2 = io::parse_gain_file(io::format_gain_file(g), "g2.toml");
  CHECK(g2.fault_policy == runtime::FaultPolicy::kJoint);
  CHECK(g2.joints[0].resolver_bits == 16);
  CHECK(g2.joints[0].position_min_rad == -100.0);
  for (const auto& [arm, rt, what] : std::vector<std::tuple<std::string, std::string, std::string>>{
           {"[arm]\nfault_policy = \"none\"", "", "fault_policy `none`"},
           {"[arm]\npolicy = \"arm\"", "", "policy"},
           {"", "dac_bits = 12.0", "dac_bits` must be an integer"},
           {"", "dac_bits = 30", "dac_bits` must be an integer from 2 to 24"},
           {"", "resolver_bits = 3", "resolver_bits` must be an integer from 4 to 24 (or 0: off)"},
           {"", "resolver_bits = true", "not a boolean"},
           {"", "counts_per_unit = 0", "counts_per_unit must be a positive"},
           {"", "counts_per_unit = -3.2", "counts_per_unit must be a positive"},
           {"", "dac_bits = 10", "beyond the 10-bit DAC's range"},
           {"", "position_min_rad = 1.0\nposition_max_rad = 1.0", "must be below position_max_rad"},
           {"", "dac_bit = 16", "dac_bit"},
       }) {
    INFO(arm << " / " << rt);
    try {
      parse(arm, rt);
      FAIL("accepted");
    } catch (const InputError& e) {
      CHECK_THAT(e.what(), Catch::Contains(what));
      CHECK_THAT(e.what(), Catch::Contains("g.toml:"));
    }
  }
}
