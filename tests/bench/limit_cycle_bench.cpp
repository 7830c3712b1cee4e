// the Fig. 8 family (8 ratios x 4 plants) without --exact (target 50 ms)
// and with the exact and simulated cycles (target 5 s).
#include <benchmark/benchmark.h>

#include "bench_data.hpp"

#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"
#include "loopsmith/model/nonlinearity.hpp"

using namespace loopsmith;
using bench::eq1;
using bench::table1;

namespace {



const std::vector<double> kRatios{1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0};

void BM_family_df(benchmark::State& state) {
  const auto ps = table1();
  const auto c = eq1();
  for (auto _ : state)
    for (const auto& p : ps) {
      const auto L = analysis::make_loop(c.tf, p, 0.0);
      for (double r : kRatios) benchmark::DoNotOptimize(analysis::find_limit_cycles(*model::make_stick_slip(0.001, r), L, {}));
    }
}
BENCHMARK(BM_family_df)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_family_exact_and_simulated_120hz(benchmark::State& state) {
  const auto ps = table1();
  const auto c = eq1();
  for (auto _ : state)
    for (const auto& p : ps) {
      const auto L = analysis::make_loop(c.tf, p, 1.0 / 120.0);
      for (double r : kRatios) {
        const auto e = model::make_stick_slip(0.001, r);
        for (const auto& y : analysis::find_limit_cycles(*e, L, {}).cycles) {
          benchmark::DoNotOptimize(analysis::simulate_cycle(c, p, *e, y, {}));
          benchmark::DoNotOptimize(analysis::exact_cycle(c, p, *e, y, {}));
        }
      }
    }
}
BENCHMARK(BM_family_exact_and_simulated_120hz)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
