// ServoComp::step (target under 50 ns) and the simulated loop in lockstep
// (target above a million periods per second).
#include <benchmark/benchmark.h>

#include "bench_data.hpp"

#include <atomic>

#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/runtime/executive.hpp"
#include "loopsmith/sim/joint_sim.hpp"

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
    sim::JointSimIo io(joint);
    runtime::ServoComp servo(eq1_config());
    runtime::Trajectory tr;
    tr.kind = runtime::Trajectory::Kind::kSine;
    tr.amplitude_rad = 0.02;
    tr.frequency_hz = 0.1;
    runtime::Executive ex({1.0 / 120.0, 1000000, true});
    const std::atomic<bool> stop{false};
    benchmark::DoNotOptimize(ex.run(servo, io, tr, nullptr, nullptr, stop));
  }
  state.counters["periods_per_s"] = benchmark::Counter(1e6 * static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_lockstep_sim_million_periods)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
