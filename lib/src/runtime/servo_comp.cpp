#include "loopsmith/runtime/servo_comp.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numbers>

namespace loopsmith::runtime {

ServoComp::ServoComp(const ServoCompConfig& config, const ServoRange& range) noexcept : cfg_(config), range_(range) {
  assert(cfg_.n_sections <= kMaxSections && cfg_.sample_time_s > 0.0);
  for (std::size_t i = 0; i < cfg_.n_sections; ++i) sections_[i] = Biquad(cfg_.sections[i]);
}

double ServoComp::cascade(double e) noexcept {
  double v = e;
  for (std::size_t i = 0; i < cfg_.n_sections; ++i) v = sections_[i].step(v);
  return cfg_.n_sections ? v : 0.0;
}

ServoOutput ServoComp::step(double reference, double measured) noexcept {
  ServoOutput out;
  if (fault_ == ServoFault::kNone) {
    if (!std::isfinite(measured)) {
      fault_ = ServoFault::kNonFiniteMeasurement;
    } else if (measured < range_.position_min_rad || measured > range_.position_max_rad) {
      fault_ = ServoFault::kMeasurementOutOfRange;
    } else if (!std::isfinite(reference)) {
      fault_ = ServoFault::kNonFiniteReference;
    }
  }
  if (fault_ != ServoFault::kNone) {
    // Safe state: no command, states held for a later reset.
    out.status = ServoStatus::kFault;
    out.integral_counts = integral_;
    last_command_ = 0.0;
    return out;
  }
  const double e = reference - measured;
  out.error_rad = e;
  const double v = cascade(e);
  if (cfg_.ki != 0.0 && advance_integral(integral_, e, e_prev_, cfg_.ki, cfg_.sample_time_s, cfg_.integral_rule,
                                          cfg_.integral_sign_change_factor, cfg_.integral_limit_counts))
    out.status = ServoStatus::kIntegralClamped;
  double u = v + integral_;
  if (!std::isfinite(e) || !std::isfinite(v) || !std::isfinite(integral_) || !std::isfinite(u)) {
    fault_ = ServoFault::kNonFiniteCommand;
    out = ServoOutput{};
    out.status = ServoStatus::kFault;
    last_command_ = 0.0;
    return out;
  }
  e_prev_ = e;
  if (u > cfg_.output_limit_counts) {
    u = cfg_.output_limit_counts;
    out.status = ServoStatus::kSaturated;
  } else if (u < -cfg_.output_limit_counts) {
    u = -cfg_.output_limit_counts;
    out.status = ServoStatus::kSaturated;
  }
  out.command_counts = u;
  out.integral_counts = integral_;
  last_command_ = u;
  last_error_ = e;
  return out;
}

bool ServoComp::switch_gains(const ServoCompConfig& next) noexcept {
  if (!fits(next)) return false;
  // What the old gains would command for a steady error equal to the last one.
  const double e = last_error_;
  const double target = last_command_;
  cfg_ = next;
  double gain = 1.0;  // DC gain of the new cascade
  for (std::size_t i = 0; i < cfg_.n_sections; ++i) {
    const auto& c = cfg_.sections[i];
    const double g = (c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2);
    sections_[i] = Biquad(c);
    sections_[i].set_steady_state(e * gain, e * gain * g);
    gain *= g;
  }
  const double v_new = cfg_.n_sections ? e * gain : 0.0;
  if (cfg_.ki != 0.0) {
    integral_ = std::clamp(target - v_new, -cfg_.integral_limit_counts, cfg_.integral_limit_counts);
  } else {
    integral_ = 0.0;
    // No integral path: the last section's first state takes the difference for one step.
    if (cfg_.n_sections) {
      Biquad& last = sections_[cfg_.n_sections - 1];
      const auto c = last.coefficients();
      const double in = e * (gain / ((c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2)));
      // Next output b0 in + s1 = target while the input holds; s2 as at rest there.
      last.set_state(target - c.b0 * in, c.b2 * in - c.a2 * target);
    }
  }
  e_prev_ = e;
  return true;
}

void ServoComp::reset() noexcept {
  for (std::size_t i = 0; i < cfg_.n_sections; ++i) sections_[i].reset();
  integral_ = e_prev_ = last_command_ = last_error_ = 0.0;
  fault_ = ServoFault::kNone;
}

SecondOrderLag::SecondOrderLag(double bandwidth_hz, double fs) noexcept {
  const double w3 = 2.0 * std::numbers::pi * bandwidth_hz;
  const double wn = w3 / std::sqrt(std::sqrt(2.0) - 1.0);
  // Tustin prewarped at the bandwidth: s = c (1 - q)/(1 + q), q = 1/z.
  const double T = 1.0 / fs;
  const double c = w3 / std::tan(0.5 * w3 * T);
  // H = wn^2 / (s + wn)^2 -> wn^2 (1 + q)^2 / (c (1 - q) + wn (1 + q))^2
  const double a = c + wn, b = wn - c;  // denominator root form: (a + b q)^2
  const double g = wn * wn / (a * a);
  BiquadCoefficients k;
  k.b0 = g;
  k.b1 = 2.0 * g;
  k.b2 = g;
  k.a1 = 2.0 * b / a;
  k.a2 = (b / a) * (b / a);
  biquad_ = Biquad(k);
}

Calibration calibrate(const double* known, const double* measured, int n) noexcept {
  Calibration r;
  if (n < 2) return r;
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i = 0; i < n; ++i) {
    sx += known[i];
    sy += measured[i];
    sxx += known[i] * known[i];
    sxy += known[i] * measured[i];
  }
  const double det = n * sxx - sx * sx;
  if (!(std::abs(det) > 1e-300 * std::max(1.0, sxx * n))) return r;
  r.scale = (n * sxy - sx * sy) / det;
  r.bias = (sy - r.scale * sx) / n;
  double ss = 0.0;
  for (int i = 0; i < n; ++i) {
    const double d = measured[i] - (r.scale * known[i] + r.bias);
    ss += d * d;
  }
  r.rms_residual = std::sqrt(ss / n);
  r.ok = true;
  return r;
}

}  // namespace loopsmith::runtime
