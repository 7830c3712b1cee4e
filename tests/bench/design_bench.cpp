// qft-drive's analysis of 100,000 plants (target under 2 s, the whole tool
// with parsing is timed by hand), and design-comp's synthesis on the four Table 1 plants at
// 120 Hz (target under 10 s).
#include <benchmark/benchmark.h>

#include "bench_data.hpp"

#include <random>

#include "loopsmith/analysis/drive.hpp"
#include "loopsmith/model/discrete_compensator.hpp"
#include "loopsmith/design/synthesis.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/model/plant.hpp"

using namespace loopsmith;
using bench::eq1;
using bench::table1;

namespace {


std::vector<model::Plant> plants(std::size_t n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::vector<model::Plant> v(n);
  for (auto& p : v) p.tf = {lti::Polynomial{0.0005311 * u(rng)}, lti::Polynomial{0.0007501 * u(rng), 0.01935 * u(rng), 1.0, 0.0}};
  return v;
}

void BM_drive_100k(benchmark::State& state) {
  static const auto ps = plants(100000);
  const auto c = eq1();
  for (auto _ : state) benchmark::DoNotOptimize(analysis::analyze_drive(ps, c.tf, {}));
}
BENCHMARK(BM_drive_100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_drive_peak_one(benchmark::State& state) {
  const auto ps = plants(1);
  const auto c = eq1();
  for (auto _ : state) benchmark::DoNotOptimize(analysis::drive_peak(c.tf, ps[0].tf, {}));
}
BENCHMARK(BM_drive_peak_one)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_synthesize_table1_120hz(benchmark::State& state) {
  auto plant = [](const char* name, lti::TransferFunction tf) {
    model::Plant p;
    p.name = name;
    p.tf = std::move(tf);
    return p;
  };
  const std::vector<model::Plant> t1 = {
      plant("1", {lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0}}),
      plant("2", {lti::Polynomial{0.0006001}, lti::Polynomial{0.0007029, 0.007587, 1.0, 0.0}}),
      plant("3", {lti::Polynomial{0.0004086}, lti::Polynomial{0.0006057, 0.02369, 1.0, 0.0}}),
      plant("4", {lti::Polynomial{0.0005094}, lti::Polynomial{0.0004542, 0.01264, 1.0, 0.0}})};
  design::DesignSpecs specs;
  specs.sample_rate_hz = 120.0;
  const auto base = eq1();
  for (auto _ : state) benchmark::DoNotOptimize(design::synthesize(t1, specs, {}, &base));
}
BENCHMARK(BM_synthesize_table1_120hz)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_discretize_eq1(benchmark::State& state) {
  const auto c = eq1();
  for (auto _ : state) benchmark::DoNotOptimize(model::discretize(c, 1.0 / 120.0, {}));
}
BENCHMARK(BM_discretize_eq1)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
