// Issue 4's figures: the Fig. 8 family (8 ratios x 4 plants) without --exact (target 50 ms)
// and with the exact and simulated cycles (target 5 s).
#include <benchmark/benchmark.h>

#include "loopsmith/analysis/cycle_simulation.hpp"
#include "loopsmith/analysis/limit_cycle.hpp"

using namespace loopsmith;

namespace {

std::vector<lti::TransferFunction> table1() {
  return {{lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0}},
          {lti::Polynomial{0.0006001}, lti::Polynomial{0.0007029, 0.007587, 1.0, 0.0}},
          {lti::Polynomial{0.0004086}, lti::Polynomial{0.0006057, 0.02369, 1.0, 0.0}},
          {lti::Polynomial{0.0005094}, lti::Polynomial{0.0004542, 0.01264, 1.0, 0.0}}};
}

io::Compensator eq1() {
  io::Compensator c;
  c.gain = 10000.0;
  c.zeros_rad_s = {0.2};
  c.poles_rad_s = {0.06, 15.0};
  c.ki = 100.0;
  c.tf = lti::TransferFunction::from_compensator_form(c.gain, c.zeros_rad_s, c.poles_rad_s, c.ki);
  return c;
}

const std::vector<double> kRatios{1.0, 1.1, 1.25, 1.5, 2.0, 3.0, 5.0, 10.0};

void BM_family_df(benchmark::State& state) {
  const auto ps = table1();
  const auto c = eq1();
  for (auto _ : state)
    for (const auto& p : ps) {
      const auto L = analysis::make_loop(c.tf, p, 0.0);
      for (double r : kRatios) benchmark::DoNotOptimize(analysis::find_limit_cycles(*analysis::make_stick_slip(0.001, r), L, {}));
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
        const auto e = analysis::make_stick_slip(0.001, r);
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
