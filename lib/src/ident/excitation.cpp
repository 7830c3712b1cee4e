#include "loopsmith/runtime/hardware.hpp"
#include "loopsmith/ident/excitation.hpp"

#include <algorithm>
#include <cmath>
#include <string_view>
#include <fmt/format.h>
#include <numbers>

#include "loopsmith/error.hpp"

namespace loopsmith::ident {

using model::Excitation;
using model::RigLog;
namespace {

void check_band(const char* of, double fs, double w_min, double w_max, double limit) {
  if (!(fs > 0.0 && std::isfinite(fs)))
    throw UsageError(fmt::format("`{}::sample_rate_hz` {} must be a positive number of Hz", of, fs));
  if (!(w_min > 0.0 && std::isfinite(w_min)))
    throw UsageError(fmt::format("`{}::w_min_rad_s` {} must be positive", of, w_min));
  if (!(w_max >= w_min && std::isfinite(w_max)))
    throw UsageError(fmt::format("`{0}::w_max_rad_s` {1} must be at least `{0}::w_min_rad_s` {2}", of, w_max, w_min));
  const double nyquist = std::numbers::pi * fs;
  if (w_max >= nyquist)
    throw UsageError(fmt::format("`{}::w_max_rad_s` {} rad/s is at or above the Nyquist frequency {:.6g} rad/s of {} Hz",
                                 of, w_max, nyquist, fs));
  if (!(limit > 0.0 && limit <= runtime::kDacMaxCounts))
    throw UsageError(fmt::format("`{}::limit_counts` {} must be in (0, {}] counts (the DAC's range)", of, limit,
                                 runtime::kDacMaxCounts));
}

double raised_cosine(double x) { return x <= 0.0 ? 0.0 : x >= 1.0 ? 1.0 : 0.5 - 0.5 * std::cos(std::numbers::pi * x); }

void check_samples(const char* of, double duration_s, double fs, const char* hint) {
  const double samples = duration_s * fs;
  if (!(samples <= static_cast<double>(kMaxExcitationSamples)))
    throw UsageError(fmt::format("the {} plan is {:.4g} s at {:g} Hz, {:.3g} samples: more than the {} a plan may have "
                                 "({})",
                                 of == std::string_view("ChirpOptions") ? "chirp" : "stepped-sine", duration_s, fs,
                                 samples, kMaxExcitationSamples, hint));
}

}  // namespace

std::vector<double> step_frequencies(const SteppedSineOptions& o) {
  std::vector<double> w(static_cast<std::size_t>(o.steps));
  for (int i = 0; i < o.steps; ++i) {
    const double f = o.steps == 1 ? 0.0 : static_cast<double>(i) / (o.steps - 1);
    w[static_cast<std::size_t>(i)] = o.w_min_rad_s * std::pow(o.w_max_rad_s / o.w_min_rad_s, f);
  }
  return w;
}

Excitation stepped_sine(const SteppedSineOptions& o, const lti::TransferFunction* plant) {
  check_band("SteppedSineOptions", o.sample_rate_hz, o.w_min_rad_s, o.w_max_rad_s, o.limit_counts);
  if (o.steps < 1 || o.steps > 10000) throw UsageError(fmt::format("`SteppedSineOptions::steps` {} must be in 1..10000", o.steps));
  if (!(o.dwell_cycles >= 1.0) || !(o.settle_cycles >= 0.0) || !(o.ramp_cycles >= 0.0) ||
      !(o.dwell_min_s >= 0.0) || !(o.settle_min_s >= 0.0))
    throw UsageError("dwell must be at least one cycle; settle, ramp and minimum times must not be negative");
  if (o.ramp_cycles > std::max(o.settle_cycles, 0.0) + 1e-12)
    throw UsageError(fmt::format("`SteppedSineOptions::ramp_cycles` {} must not exceed `SteppedSineOptions::settle_cycles` {}", o.ramp_cycles, o.settle_cycles));
  if (o.settle_cycles > 0.4 / 0.6 * o.dwell_cycles + 1e-12 || o.settle_min_s > 0.4 / 0.6 * o.dwell_min_s + 1e-12)
    throw UsageError("settle must be at most 2/3 of dwell (40 % of a step), in cycles and in seconds");
  if (o.target_amplitude_rad > 0.0 && plant == nullptr)
    throw UsageError("an amplitude schedule for a target position amplitude needs a plant model (`schedule_plant`)");
  if (!(o.amplitude_counts > 0.0 && o.amplitude_counts <= o.limit_counts) && o.target_amplitude_rad <= 0.0)
    throw UsageError(fmt::format("`SteppedSineOptions::amplitude_counts` {} must be in (0, `SteppedSineOptions::limit_counts` {}]",
                                 o.amplitude_counts, o.limit_counts));

  // The plan's length before any of it is made: a plan past the limit (a rate of 1e9 Hz, a
  // lowest frequency of 1e-5 rad/s) is refused, not grown until memory runs out.
  double total_s = 0.0;
  for (const double w : step_frequencies(o)) {
    const double period = 2.0 * std::numbers::pi / w;
    total_s += (std::ceil(std::max(o.settle_cycles, o.settle_min_s / period) - 1e-9) +
                std::ceil(std::max(o.dwell_cycles, o.dwell_min_s / period) - 1e-9)) *
               period;
  }
  check_samples("SteppedSineOptions", total_s, o.sample_rate_hz,
                "a lower `SteppedSineOptions::sample_rate_hz`, a higher `SteppedSineOptions::w_min_rad_s` or fewer cycles");

  const double T = 1.0 / o.sample_rate_hz;
  Excitation e;
  double phase = 0.0;
  double t0 = 0.0;  // step start
  double last_amp = 0.0;
  for (const double w : step_frequencies(o)) {
    double amp = o.amplitude_counts;
    if (o.target_amplitude_rad > 0.0) {
      const double g = std::abs(plant->at(w));
      amp = g > 0.0 ? o.target_amplitude_rad / g : o.limit_counts;
      amp = std::clamp(amp, std::min(o.min_amplitude_counts, o.limit_counts), o.limit_counts);
    }
    const double period = 2.0 * std::numbers::pi / w;
    const double settle = std::ceil(std::max(o.settle_cycles, o.settle_min_s / period) - 1e-9);
    const double dwell = std::ceil(std::max(o.dwell_cycles, o.dwell_min_s / period) - 1e-9);
    const double duration = (settle + dwell) * period;
    const double ramp = o.ramp_cycles * period;
    // Samples whose time falls in [t0, t0 + duration).
    const auto k0 = static_cast<long>(std::ceil(t0 / T - 1e-9));
    const auto k1 = static_cast<long>(std::ceil((t0 + duration) / T - 1e-9));
    for (long k = k0; k < k1; ++k) {
      const double t = static_cast<double>(k) * T;
      const double tau = t - t0;
      const double a = ramp > 0.0 ? last_amp + (amp - last_amp) * raised_cosine(tau / ramp) : amp;
      e.t.push_back(t);
      e.u.push_back(std::clamp(a * std::sin(phase + w * tau), -o.limit_counts, o.limit_counts));
      e.w_rad_s.push_back(w);
    }
    e.step_amplitude.push_back(amp);
    phase = std::fmod(phase + w * duration, 2.0 * std::numbers::pi);
    t0 += duration;
    last_amp = amp;
  }
  return e;
}

Excitation log_chirp(const ChirpOptions& o) {
  check_band("ChirpOptions", o.sample_rate_hz, o.w_min_rad_s, o.w_max_rad_s, o.limit_counts);
  if (!(o.duration_s > 0.0 && o.duration_s <= 1e6)) throw UsageError(fmt::format("`ChirpOptions::duration_s` {} s must be in (0, 1e6]", o.duration_s));
  if (!(o.taper_s >= 0.0 && 2.0 * o.taper_s <= o.duration_s))
    throw UsageError(fmt::format("`ChirpOptions::taper_s` {} s must be in [0, duration/2]", o.taper_s));
  if (!(o.amplitude_counts > 0.0 && o.amplitude_counts <= o.limit_counts))
    throw UsageError(fmt::format("`ChirpOptions::amplitude_counts` {} must be in (0, `ChirpOptions::limit_counts` {}]",
                                 o.amplitude_counts, o.limit_counts));
  check_samples("ChirpOptions", o.duration_s, o.sample_rate_hz,
                "a lower `ChirpOptions::sample_rate_hz` or a shorter `ChirpOptions::duration_s`");
  const double T = 1.0 / o.sample_rate_hz;
  const auto n = static_cast<long>(std::floor(o.duration_s / T + 1e-9)) + 1;
  const double ratio = o.w_max_rad_s / o.w_min_rad_s;
  const double L = ratio > 1.0 ? o.duration_s / std::log(ratio) : 0.0;
  Excitation e;
  e.t.reserve(static_cast<std::size_t>(n));
  e.u.reserve(static_cast<std::size_t>(n));
  for (long k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * T;
    const double phi = L > 0.0 ? o.w_min_rad_s * L * std::expm1(t / L) : o.w_min_rad_s * t;
    double env = 1.0;
    if (o.taper_s > 0.0) env = raised_cosine(std::min(t, o.duration_s - t) / o.taper_s);
    e.t.push_back(t);
    e.u.push_back(std::clamp(o.amplitude_counts * env * std::sin(phi), -o.limit_counts, o.limit_counts));
  }
  return e;
}

model::Excitation stepped_sine_levels(const SteppedSineOptions& o, const std::vector<double>& levels) {
  if (levels.empty()) throw UsageError("`stepped_sine_levels`: no level");
  if (o.target_amplitude_rad > 0.0)
    throw UsageError("`SteppedSineOptions::target_amplitude_rad` schedules one sweep's amplitude: not with levels");
  model::Excitation all;
  const double T = 1.0 / o.sample_rate_hz;
  for (double a : levels) {
    SteppedSineOptions one = o;
    one.amplitude_counts = a;
    const model::Excitation e = stepped_sine(one);
    const double t0 = static_cast<double>(all.t.size()) * T;
    for (double t : e.t) all.t.push_back(t0 + t);
    all.u.insert(all.u.end(), e.u.begin(), e.u.end());
    all.w_rad_s.insert(all.w_rad_s.end(), e.w_rad_s.begin(), e.w_rad_s.end());
    all.step_amplitude.insert(all.step_amplitude.end(), e.step_amplitude.begin(), e.step_amplitude.end());
  }
  return all;
}

}  // namespace loopsmith::ident
