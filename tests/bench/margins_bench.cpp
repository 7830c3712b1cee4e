// Full margins (all crossings, GM, PM, delay margin, Ms, stability) of random loops: Eq. 1
// times third-order type-1 plants with coefficients within +-50 % of Table 1's first plant
// (with the grid check on, ~65-80 us a loop on one core; ~13 us without), and the Monte Carlo's
// polynomial route on the same loops from their coefficients (lti::SeriesMargins, ~1.5 us).
// Also the eigenvalue route for comparison, the nichols analysis of a 100,000-plant set from TOML
// text, and nichols --confidence on Table 1's four plants at 10,000 and 1,000,000 samples.
#include <benchmark/benchmark.h>

#include <fmt/format.h>
#include <cmath>
#include <random>

#include "loopsmith/analysis/nichols.hpp"
#include "loopsmith/analysis/uncertainty.hpp"
#include "loopsmith/report/nichols_report.hpp"
#include "loopsmith/io/plant_set.hpp"
#include "loopsmith/lti/margins.hpp"

using namespace loopsmith;

namespace {

lti::TransferFunction eq1() {
  const double z[] = {0.2};
  const double p[] = {0.06, 15.0};
  return lti::TransferFunction::from_compensator_form(10000.0, z, p, 100.0);
}

std::vector<lti::TransferFunction> random_loops(std::size_t n) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  const auto gc = eq1();
  std::vector<lti::TransferFunction> loops;
  loops.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const lti::TransferFunction p(lti::Polynomial{0.0005311 * u(rng)},
                                  lti::Polynomial{0.0007501 * u(rng), 0.01935 * u(rng), 1.0, 0.0});
    loops.push_back(lti::series(gc, p));
  }
  return loops;
}

const std::vector<lti::TransferFunction>& loops() {
  static const auto l = random_loops(100000);
  return l;
}

void BM_margins_100k(benchmark::State& state) {
  const auto& ls = loops();
  for (auto _ : state) {
    double acc = 0.0;
    for (const auto& l : ls) {
      const auto m = lti::margins(l);
      acc += m.gain_margin_db + m.phase_margin_deg + m.ms_db + m.delay_margin_s;
    }
    benchmark::DoNotOptimize(acc);
  }
  // Seconds per loop (kIsRate | kInvert); the report prints it with an SI prefix (u = us).
  state.counters["per_loop"] = benchmark::Counter(static_cast<double>(state.iterations() * ls.size()),
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_margins_100k)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The same loops already factored (as the Monte Carlo's samples are), without and with the grid.
void margins_of_factored(benchmark::State& state, bool verify) {
  static const auto zs = [] {
    std::vector<lti::Zpk> z;
    for (std::size_t i = 0; i < 20000; ++i) z.push_back(lti::zpk(loops()[i]));
    return z;
  }();
  lti::MarginsOptions o;
  o.verify = verify;
  for (auto _ : state) {
    double acc = 0.0;
    for (const auto& l : zs) {
      const auto m = lti::margins(l, o);
      acc += m.gain_margin_db + m.phase_margin_deg + m.ms_db + m.delay_margin_s;
    }
    benchmark::DoNotOptimize(acc);
  }
  state.counters["per_loop"] = benchmark::Counter(static_cast<double>(state.iterations() * zs.size()),
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
void BM_margins_factored_verified(benchmark::State& state) { margins_of_factored(state, true); }
void BM_margins_factored_unverified(benchmark::State& state) { margins_of_factored(state, false); }
// The Monte Carlo's route for a sample (issue goal: under 1.5 us a loop): the plant's coefficients
// expanded on the nominal loop's scale, times the compensator's expansion made once, and the
// margins from the polynomials (lti::SeriesMargins; the same as polynomial_margins(series(...))).
void BM_polynomial_margins_from_coefficients(benchmark::State& state) {
  static const auto plants = [] {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> u(0.5, 1.5);
    std::vector<lti::TransferFunction> p;
    for (int i = 0; i < 20000; ++i)
      p.emplace_back(lti::Polynomial{0.0005311 * u(rng)}, lti::Polynomial{0.0007501 * u(rng), 0.01935 * u(rng), 1.0, 0.0});
    return p;
  }();
  const double scale = lti::expand(lti::zpk(loops().front())).scale;
  const auto gc = eq1();
  const lti::SeriesMargins margins_of(&gc, scale);
  long declined = 0;
  lti::Margins m;
  for (auto _ : state) {
    double acc = 0.0;
    for (const auto& p : plants) {
      if (!margins_of(p.num().ascending(), p.den().ascending(), m)) {
        ++declined;
        continue;
      }
      acc += m.gain_margin_db + m.phase_margin_deg + m.ms_db + m.delay_margin_s;
    }
    benchmark::DoNotOptimize(acc);
  }
  state.counters["per_loop"] = benchmark::Counter(static_cast<double>(state.iterations() * plants.size()),
                                                  benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["declined"] = static_cast<double>(declined);
}
BENCHMARK(BM_polynomial_margins_from_coefficients)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

BENCHMARK(BM_margins_factored_verified)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);
BENCHMARK(BM_margins_factored_unverified)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_sampled_margins(benchmark::State& state) {
  const auto gc = eq1();
  const lti::TransferFunction p(lti::Polynomial{0.0005311}, lti::Polynomial{0.0007501, 0.01935, 1.0, 0.0});
  for (auto _ : state) benchmark::DoNotOptimize(lti::sampled_margins(gc, p, 1.0 / 120.0));
}
BENCHMARK(BM_sampled_margins)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

// The degree-31 case that once ran past 60 s: the elbow times 14 resonant sections from 100 to
// 3000 rad/s (zeta 0.05), with Eq. 1, sampled at 120 Hz and continuous (target: well under 1 s).
lti::TransferFunction degree31() {
  lti::Polynomial den{0.0007501, 0.01935, 1.0, 0.0};
  for (int i = 0; i < 14; ++i) {
    const double w = 100.0 * std::pow(30.0, i / 13.0);
    den = den * lti::Polynomial{1.0 / (w * w), 0.1 / w, 1.0};
  }
  return {lti::Polynomial{0.0005311}, den};
}

void BM_degree31_sampled(benchmark::State& state) {
  const auto gc = eq1();
  const auto p = degree31();
  for (auto _ : state) benchmark::DoNotOptimize(lti::sampled_margins(gc, p, 1.0 / 120.0));
}
BENCHMARK(BM_degree31_sampled)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_degree31_continuous(benchmark::State& state) {
  const auto l = lti::series(eq1(), degree31());
  for (auto _ : state) benchmark::DoNotOptimize(lti::margins(l));
}
BENCHMARK(BM_degree31_continuous)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_companion_roots_two_problems(benchmark::State& state) {
  // What a general eigenvalue route costs: the roots of |N|^2 - |D|^2 and Im(N conj D) / w.
  const auto& l = loops().front();
  const lti::Polynomial p1 = l.den() * l.den() + l.num() * l.num();
  const lti::Polynomial p2 = l.den() * lti::Polynomial{1.0, 0.0} + l.num();
  for (auto _ : state) {
    benchmark::DoNotOptimize(p1.roots());
    benchmark::DoNotOptimize(p2.roots());
  }
}
BENCHMARK(BM_companion_roots_two_problems)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

std::string plant_set_text(std::size_t n) {
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.5, 1.5);
  std::string s;
  for (std::size_t i = 0; i < n; ++i)
    s += fmt::format("[[plant]]\nname = \"p{}\"\nnum = [{:.6g}]\nden = [{:.6g}, {:.6g}, 1.0, 0.0]\n\n", i,
                     0.0005311 * u(rng), 0.0007501 * u(rng), 0.01935 * u(rng));
  return s;
}

void BM_nichols_100k_plants(benchmark::State& state) {
  static const std::string text = plant_set_text(100000);
  const auto gc = eq1();
  for (auto _ : state) {
    const auto set = io::parse_plant_set(text, "bench.toml");
    const auto r = analysis::analyze_nichols(set.plants, &gc, {});
    benchmark::DoNotOptimize(report::margins_table(r));
  }
}
BENCHMARK(BM_nichols_100k_plants)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);



// nichols --confidence on the four Table 1 plants, each with a 1 % correlated covariance on its
// three coefficients, continuous: 10,000 Monte Carlo samples a plant (issue goal: 1,000,000 a plant
// in 5 s), and the first order alone (the smallest cloud, 100 samples) against plain margins.
std::vector<model::Plant> uncertain_table1() {
  const double t1[4][4] = {{0.0005311, 0.0007501, 0.01935, 1.0}, {0.0006001, 0.0007029, 0.007587, 1.0},
                           {0.0004086, 0.0006057, 0.02369, 1.0}, {0.0005094, 0.0004542, 0.01264, 1.0}};
  std::vector<model::Plant> plants;
  for (const auto& c : t1) {
    model::Plant p;
    p.name = fmt::format("plant {}", plants.size() + 1);
    p.tf = lti::TransferFunction(lti::Polynomial{c[0]}, lti::Polynomial{c[1], c[2], c[3], 0.0});
    const double sd[3] = {0.01 * c[0], 0.01 * c[1], 0.01 * c[2]};
    const double rho[3][3] = {{1.0, 0.5, -0.2}, {0.5, 1.0, 0.3}, {-0.2, 0.3, 1.0}};
    model::PlantUncertainty u;
    u.parameters = {{true, 0}, {false, 0}, {false, 1}};
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) u.covariance.push_back(rho[i][k] * sd[i] * sd[k]);
    p.uncertainty = u;
    plants.push_back(p);
  }
  return plants;
}

// nichols --confidence on the four plants, state.range(0) samples a plant (the figure:
// 1,000,000 in under 5 s on two cores).
void BM_confidence_table1(benchmark::State& state) {
  const auto plants = uncertain_table1();
  const auto gc = eq1();
  analysis::UncertaintyOptions uo;
  uo.samples = state.range(0);
  for (auto _ : state) benchmark::DoNotOptimize(analysis::analyze_uncertainty(plants, &gc, {}, uo));
  state.counters["margins_per_s"] = benchmark::Counter(4.0 * static_cast<double>(uo.samples * state.iterations()),
                                                       benchmark::Counter::kIsRate);
}
BENCHMARK(BM_confidence_table1)->Arg(10000)->Unit(benchmark::kMillisecond)->UseRealTime()->Repetitions(3)->ReportAggregatesOnly(true);
BENCHMARK(BM_confidence_table1)->Arg(1000000)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1)->Repetitions(3)->ReportAggregatesOnly(true);

// The first-order intervals alone on the same four loops (issue goal: under 3 times the plain
// margins below).
void BM_first_order_table1(benchmark::State& state) {
  const auto plants = uncertain_table1();
  const auto gc = eq1();
  analysis::UncertaintyOptions uo;
  uo.first_order_only = true;
  for (auto _ : state) benchmark::DoNotOptimize(analysis::analyze_uncertainty(plants, &gc, {}, uo));
}
BENCHMARK(BM_first_order_table1)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_plain_margins_table1(benchmark::State& state) {
  const auto plants = uncertain_table1();
  const auto gc = eq1();
  for (auto _ : state) benchmark::DoNotOptimize(analysis::analyze_nichols(plants, &gc, {}));
}
BENCHMARK(BM_plain_margins_table1)->Unit(benchmark::kMicrosecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
