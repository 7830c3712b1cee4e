// Issue 7's figures: one 20 s fine-motion task on the simulated Titan II (three hydraulic joints,
// Newton-Euler arm, stick-slip friction, base sensor, 7 ms control period) in under 20 ms, and a
// whole tuning run (the 75 % rule, the searched PI, the base-sensor gains on all five tasks) in
// under 60 s.
#include <benchmark/benchmark.h>

#include <cmath>

#include "loopsmith/design/basesensor_tuning.hpp"
#include "loopsmith/sim/titan_arm.hpp"

using namespace loopsmith;

namespace {

void BM_titan_triangle_task_20s(benchmark::State& state) {
  sim::TitanArmOptions o;
  const Eigen::Vector3d q0(0.0, 0.5, -1.0);
  const double amp = 1.5 * M_PI / 180.0;
  for (auto _ : state) {
    sim::TitanArm arm(o, q0);
    std::array<double, 3> integral{};
    double se = 0.0;
    for (int k = 0; k < static_cast<int>(20.0 / o.control_period_s); ++k) {
      const double ph = std::fmod(arm.time() * 0.1, 1.0);
      const double tri = amp * (ph < 0.25 ? 4 * ph : ph < 0.75 ? 2 - 4 * ph : 4 * ph - 4);
      const std::array<double, 3> qd{q0(0), q0(1), q0(2) + tri};
      const auto q = arm.resolver();
      std::array<double, 3> u{};
      for (int i = 0; i < 3; ++i) {
        const double e = qd[static_cast<std::size_t>(i)] - q[static_cast<std::size_t>(i)];
        integral[static_cast<std::size_t>(i)] += e * o.control_period_s;
        u[static_cast<std::size_t>(i)] = 20000.0 * e + 20000.0 * integral[static_cast<std::size_t>(i)];
      }
      arm.step(u);
      se += std::pow(qd[2] - arm.q()(2), 2);
    }
    benchmark::DoNotOptimize(se);
  }
}
BENCHMARK(BM_titan_triangle_task_20s)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The same task through sim::run_task, P + base sensor (estimator and Eqs. 8-9 every period).
void BM_titan_basesensor_task_20s(benchmark::State& state) {
  const sim::FineMotionSetup s;
  const auto task = sim::paper_tasks()[0];
  for (auto _ : state) benchmark::DoNotOptimize(sim::run_task(s, task, sim::BaseSensorTuning{188.0, 94.0, 0.03}).rms);
}
BENCHMARK(BM_titan_basesensor_task_20s)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_tune_basesensor_whole_run(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(design::tune_base_sensor(sim::FineMotionSetup{}).objective);
}
BENCHMARK(BM_tune_basesensor_whole_run)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
