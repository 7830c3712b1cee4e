// ServoComp::step (target under 50 ns), the whole arm's period (six servo joints and three
// base-sensor joints: target under 1 us), and the simulated loop in lockstep (one joint: above a
// million periods per second; the six-joint arm: above 100,000).
#include <benchmark/benchmark.h>

#include "bench_data.hpp"

#include <atomic>

#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/sim/arm_sim.hpp"
#include "loopsmith/sim/joint_sim.hpp"

#include <memory>
#include <vector>

using namespace loopsmith;
using bench::eq1;
using bench::table1;

namespace {

runtime::ServoCompConfig eq1_config() {
  const auto c = eq1();
  return model::to_servo_config(model::discretize(c, 1.0 / 120.0, {}), 2047.0, 1000.0, 0.0);
}

void BM_servo_comp_step(benchmark::State& state) {
  runtime::ServoComp s(eq1_config());
  double y = 0.0;
  for (auto _ : state) {
    const auto o = s.step(0.01, y);
    y = 1e-6 * o.command_counts;
    benchmark::DoNotOptimize(o);
  }
}
BENCHMARK(BM_servo_comp_step)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_lockstep_sim_million_periods(benchmark::State& state) {
  const lti::TransferFunction p(lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  for (auto _ : state) {
    sim::JointSim joint(p, {});
    runtime::Trajectory tr;
    tr.kind = runtime::Trajectory::Kind::kSine;
    tr.amplitude_rad = 0.02;
    tr.frequency_hz = 0.1;
    sim::ArmSimIo io({{&joint, 0, nullptr}}, nullptr, 0, 1.0 / 120.0);
    runtime::ArmLoop arm;
    arm.add_servo(eq1_config(), {}, tr);
    runtime::Executive ex({1.0 / 120.0, 1000000, true});
    const std::atomic<bool> stop{false};
    benchmark::DoNotOptimize(ex.run(arm, io, nullptr, nullptr, stop));
  }
  state.counters["periods_per_s"] = benchmark::Counter(1e6 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_lockstep_sim_million_periods)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// The arm of [HDTS] section 2 and [MFBS]: six servo joints (Eq. 1 on each) and the three joints
// of P + base-sensor control, one period of ArmLoop::step: unwrap, six servos, Eq. 6 and Eqs.
// 8-9, the fault policy, the delay, the records.
void BM_arm_step_six_servo_three_base_sensor(benchmark::State& state) {
  runtime::Trajectory tr;
  tr.kind = runtime::Trajectory::Kind::kSine;
  tr.amplitude_rad = 0.02;
  tr.frequency_hz = 0.1;
  runtime::ArmLoop arm;
  for (int i = 0; i < 6; ++i) arm.add_servo(eq1_config(), {}, tr);
  runtime::BaseSensorGains<3> g;
  g.K_p = {10542.0, 11111.0, 2003.0};
  g.K_ff = {35.4, 33.5, 186.0};
  g.K_int = {365.0, 347.0, 1923.0};
  arm.add_base_sensor(runtime::BaseSensorController<3>(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), g, 0.007),
                      {}, {&tr, &tr, &tr});
  runtime::ArmReading in;
  in.base.force = Eigen::Vector3d(1.0, -2.0, -700.0);
  in.base.moment = Eigen::Vector3d(3.0, 40.0, 0.5);
  std::array<double, runtime::kMaxJoints> u{};
  std::array<runtime::LogRecord, runtime::kMaxJoints> rec{};
  double t = 0.0;
  for (auto _ : state) {
    for (std::size_t i = 0; i < 9; ++i) in.position[i] = 1e-6 * u[i] + (i >= 6 ? 0.5 : 0.0);
    benchmark::DoNotOptimize(arm.step(t, in, false, u, rec));
    t += 1.0 / 120.0;
  }
}
BENCHMARK(BM_arm_step_six_servo_three_base_sensor)->Repetitions(5)->ReportAggregatesOnly(true);

// Six simulated servo joints (Table 1's plants in turn, friction on) in lockstep for 100,000 periods.
void BM_lockstep_six_joint_arm(benchmark::State& state) {
  const auto plants = table1();
  for (auto _ : state) {
    std::vector<std::unique_ptr<sim::JointSim>> joints;
    std::vector<sim::ArmSimJoint> sj;
    runtime::Trajectory tr;
    tr.kind = runtime::Trajectory::Kind::kSine;
    tr.amplitude_rad = 0.02;
    tr.frequency_hz = 0.1;
    runtime::ArmLoop arm;
    for (std::size_t i = 0; i < 6; ++i) {
      joints.push_back(std::make_unique<sim::JointSim>(plants[i % plants.size()], sim::JointSimOptions{}));
      sj.push_back({joints.back().get(), 0, nullptr});
      arm.add_servo(eq1_config(), {}, tr);
    }
    sim::ArmSimIo io(sj, nullptr, 0, 1.0 / 120.0);
    runtime::Executive ex({1.0 / 120.0, 100000, true});
    const std::atomic<bool> stop{false};
    benchmark::DoNotOptimize(ex.run(arm, io, nullptr, nullptr, stop));
  }
  state.counters["periods_per_s"] = benchmark::Counter(1e5 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_lockstep_six_joint_arm)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

// The base-sensor arm as servo-run --io sim runs it: P + base-sensor control on the simulated
// Titan II (Newton-Euler, hydraulics and stick-slip in 1 ms substeps, the base sensor's noise),
// 20 s at 7 ms, holding the start posture.
void BM_lockstep_titan_base_sensor_arm(benchmark::State& state) {
  runtime::BaseSensorGains<3> g;
  g.K_p = {10542.754244640098, 11111.103203366285, 2003.2723563005197};
  g.K_ff = {35.35692508634577, 33.548367359108, 186.07523378392514};
  g.K_int = {365.3929827677829, 346.7026045505229, 1922.9778756348278};
  const long periods = 2857;
  for (auto _ : state) {
    sim::TitanArm titan({}, Eigen::Vector3d(0.0, 0.5, -1.0));
    std::array<runtime::Trajectory, 3> refs;  // holding the start posture against gravity and friction
    refs[1].amplitude_rad = 0.5;
    refs[2].amplitude_rad = -1.0;
    runtime::ArmLoop arm;
    arm.add_base_sensor(runtime::BaseSensorController<3>(runtime::BaseSensorEstimator<3>(runtime::titan_ii_links()), g, 0.007),
                        {}, {&refs[0], &refs[1], &refs[2]});
    sim::ArmSimIo io({{nullptr, 0, nullptr}, {nullptr, 0, nullptr}, {nullptr, 0, nullptr}}, &titan, 0, 0.007);
    runtime::Executive ex({0.007, periods, true});
    const std::atomic<bool> stop{false};
    benchmark::DoNotOptimize(ex.run(arm, io, nullptr, nullptr, stop));
  }
  state.counters["periods_per_s"] =
      benchmark::Counter(static_cast<double>(periods) * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_lockstep_titan_base_sensor_arm)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
