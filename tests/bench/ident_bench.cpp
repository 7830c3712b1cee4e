// a one-hour 1 kHz log (3.6 million rows) parsed, analyzed and fitted in
// under 3 s on one core, CSV parsing above 300 MB/s, and a two-minute 120 Hz sweep fitted in the
// time domain in under 0.1 s.
#include <benchmark/benchmark.h>

#include <fmt/format.h>

#include "loopsmith/ident/excitation.hpp"
#include "loopsmith/ident/fit.hpp"
#include "loopsmith/ident/frf.hpp"
#include "loopsmith/ident/rig_sim.hpp"
#include "loopsmith/io/log_csv.hpp"

using namespace loopsmith;

namespace {

const lti::TransferFunction kPlant2(lti::Polynomial{0.0006001}, lti::Polynomial{0.0007029, 0.007587, 1.0, 0.0});

std::string csv_of(const model::RigLog& log) {
  std::string out = "t,u,y\n";
  out.reserve(log.t.size() * 32);
  for (std::size_t k = 0; k < log.t.size(); ++k) out += fmt::format("{:.10g},{:.0f},{:.10g}\n", log.t[k], log.u[k], log.y[k]);
  return out;
}

model::RigLog make_log(double fs, double duration_s) {
  ident::SteppedSineOptions o;
  o.sample_rate_hz = fs;
  o.steps = 30;
  o.amplitude_counts = 300.0;
  // Dwell and settle stretched so that the steps fill the duration.
  o.dwell_min_s = 0.63 * duration_s / o.steps;
  o.settle_min_s = 0.37 * duration_s / o.steps;
  ident::RigOptions rig;
  rig.sample_rate_hz = fs;
  rig.bias_counts = 12.0;
  rig.noise_rad = 3e-4;
  rig.resolver_count_rad = 2.0 * 3.141592653589793 / 4096.0;
  return ident::simulate_rig(kPlant2, ident::stepped_sine(o).u, rig);
}

const std::string& hour_csv() {
  static const std::string text = csv_of(make_log(1000.0, 3600.0));
  return text;
}
const std::string& sweep_csv() {
  static const std::string text = csv_of(make_log(120.0, 120.0));
  return text;
}

model::PlantFit fit_all(const std::string& text, bool time_domain) {
  const auto table = io::parse_log_csv(text, "log.csv");
  const auto s = io::load_signals(table, {});
  ident::FitOptions o;
  o.sample_rate_hz = 1.0 / s.sample_time_s;
  auto f = ident::fit_frequency_response(ident::analyze_stepped_sine(s), o);
  if (time_domain) f = ident::fit_time_domain(s, f, o);
  return f;
}

void BM_parse_log_csv_hour_1khz(benchmark::State& state) {
  const auto& text = hour_csv();
  for (auto _ : state) benchmark::DoNotOptimize(io::parse_log_csv(text, "log.csv"));
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) * static_cast<int64_t>(text.size()));
  state.counters["rows"] = static_cast<double>(std::count(text.begin(), text.end(), '\n') - 1);
}
BENCHMARK(BM_parse_log_csv_hour_1khz)->UseRealTime()->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_fit_hour_1khz_parse_analyze_frequency_time(benchmark::State& state) {
  const auto& text = hour_csv();
  for (auto _ : state) {
    const auto f = fit_all(text, true);
    if (!f.converged) state.SkipWithError(f.message.c_str());
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_fit_hour_1khz_parse_analyze_frequency_time)->Unit(benchmark::kMillisecond)->Repetitions(3)->ReportAggregatesOnly(true);

void BM_fit_two_minute_120hz_sweep_whole_chain(benchmark::State& state) {
  const auto& text = sweep_csv();
  for (auto _ : state) {
    const auto f = fit_all(text, true);
    if (!f.converged) state.SkipWithError(f.message.c_str());
    benchmark::DoNotOptimize(f);
  }
}
BENCHMARK(BM_fit_two_minute_120hz_sweep_whole_chain)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_fit_two_minute_120hz_sweep_time_domain_only(benchmark::State& state) {
  const auto table = io::parse_log_csv(sweep_csv(), "log.csv");
  const auto s = io::load_signals(table, {});
  ident::FitOptions o;
  o.sample_rate_hz = 1.0 / s.sample_time_s;
  const auto start = ident::fit_frequency_response(ident::analyze_stepped_sine(s), o);
  for (auto _ : state) benchmark::DoNotOptimize(ident::fit_time_domain(s, start, o));
}
BENCHMARK(BM_fit_two_minute_120hz_sweep_time_domain_only)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

}  // namespace

BENCHMARK_MAIN();
