// one 20 s fine-motion task on the simulated Titan II (three hydraulic joints,
// Newton-Euler arm, stick-slip friction, base sensor, 7 ms control period) in under 20 ms, and a
// whole tuning run (the 75 % rule, the searched PI, the base-sensor gains on all five tasks) in
// under 60 s.
#include <benchmark/benchmark.h>

#include "loopsmith/design/basesensor_tuning.hpp"

using namespace loopsmith;

namespace {

void BM_titan_triangle_task_20s(benchmark::State& state) {
  const sim::FineMotionSetup s;
  const auto task = sim::paper_tasks()[0];
  for (auto _ : state) benchmark::DoNotOptimize(sim::run_task(s, task, model::PiGains{20000.0, 20000.0}).rms);
}
BENCHMARK(BM_titan_triangle_task_20s)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The same task, P + base sensor (estimator and Eqs. 8-9 every period).
void BM_titan_basesensor_task_20s(benchmark::State& state) {
  const sim::FineMotionSetup s;
  const auto task = sim::paper_tasks()[0];
  for (auto _ : state) benchmark::DoNotOptimize(sim::run_task(s, task, model::BaseSensorTuning{188.0, 94.0, 0.03}).rms);
}
BENCHMARK(BM_titan_basesensor_task_20s)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_tune_basesensor_whole_run(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(design::tune_base_sensor(sim::FineMotionSetup{}).objective);
}
BENCHMARK(BM_tune_basesensor_whole_run)->Unit(benchmark::kSecond)->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
