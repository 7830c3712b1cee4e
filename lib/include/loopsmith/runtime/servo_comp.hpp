// servo_comp(): the joint servo at the heart of every loop of the slave arms ([HDTS],
// section 2, Fig. 5), run at 120 Hz: the discrete compensator of a gain file,
//   u = cascade of second-order sections (e) + I,   e = reference - measurement,
// with the paper's anti-windup on the integral path I (section 4, step 3): I is clamped to
// +-integral_limit, and reduced at once (multiplied by integral_sign_change_factor, 0 clears it)
// when the error changes sign; the command saturates at +-output_limit counts.
//
// Real-time rules (STYLE.md): sizes fixed at compile time, nothing allocated after
// construction, step() noexcept, returning a status. A measurement or reference that is not
// finite, or a measurement outside [position_min, position_max], puts the servo in its safe
// state in the same step (command 0, states held) and latches a fault that only reset() clears;
// so does a command that would not be finite (a reference of 1e306 rad, sections that overflow):
// a non-finite command never leaves step().
// switch_gains() changes to another gain set without a step in the command.
#pragma once

#include <array>
#include <cstdint>

#include "loopsmith/runtime/biquad.hpp"
#include "loopsmith/runtime/servo_config.hpp"

namespace loopsmith::runtime {

enum class ServoStatus : std::uint8_t {
  kOk = 0,
  kIntegralClamped = 1,  ///< the integral sits at its clamp
  kSaturated = 2,        ///< the command sits at the output limit
  kFault = 3,            ///< safe state: command 0 until reset()
};

enum class ServoFault : std::uint8_t {
  kNone = 0,
  kNonFiniteMeasurement,
  kMeasurementOutOfRange,
  kNonFiniteReference,
  kNonFiniteCommand,  ///< the error, a section's output or the command overflowed (not finite)
  kResolverReading,   ///< a resolver reading that is not a whole count of its range
  kResolverStep,      ///< the resolver moved a quarter turn or more in one period (hardware.hpp)
  kArm,               ///< another joint of the arm faulted, under the arm policy (executive.hpp)
};

struct ServoRange {
  double position_min_rad = -3.2;  ///< a measurement below is a fault. Unit: [rad]
  double position_max_rad = 3.2;   ///< a measurement above is a fault. Unit: [rad]
};

struct ServoOutput {
  double command_counts = 0.0;   ///< to the DAC. Unit: [counts]
  double integral_counts = 0.0;  ///< the integral term after this step. Unit: [counts]
  double error_rad = 0.0;        ///< reference - measurement. Unit: [rad]
  ServoStatus status = ServoStatus::kOk;
};

/// One period of the integral path with the paper's anti-windup: reduced at once (times
/// sign_change_factor) when the error changes sign, advanced by the rule, clamped at +-limit.
/// Returns whether the clamp held it. ServoComp::step runs it; so do the models of its loop
/// (analysis/cycle_simulation), so that they run the servo's arithmetic, not a copy of it.
inline bool advance_integral(double& integral, double e, double e_prev, double ki, double T, IntegralRule rule,
                             double sign_change_factor, double limit) noexcept {
  if ((e > 0.0 && e_prev < 0.0) || (e < 0.0 && e_prev > 0.0)) integral *= sign_change_factor;
  integral += rule == IntegralRule::kTrapezoidal ? ki * T * 0.5 * (e + e_prev) : ki * T * e_prev;
  if (integral > limit) {
    integral = limit;
    return true;
  }
  if (integral < -limit) {
    integral = -limit;
    return true;
  }
  return false;
}

class ServoComp {
 public:
  /// The config must be valid (io::read_gain_file validates); asserted in debug builds.
  explicit ServoComp(const ServoCompConfig& config, const ServoRange& range = {}) noexcept;

  ServoOutput step(double reference_rad, double measured_rad) noexcept;

  /// Switches to another gain set without a bump: the integral (or, without one, the last
  /// section's state) takes the difference, so that the next command continues from the last.
  /// Returns false (and keeps the running gains) if the new set does not fit.
  bool switch_gains(const ServoCompConfig& config) noexcept;

  /// Whether switch_gains() would take this set.
  static bool fits(const ServoCompConfig& config) noexcept {
    return config.n_sections <= kMaxSections && config.sample_time_s > 0.0;
  }

  /// Latches a fault found outside the servo (the joint's resolver): the safe state from this
  /// step on, as for the servo's own faults. kNone is ignored.
  void trip(ServoFault f) noexcept {
    if (fault_ == ServoFault::kNone) fault_ = f;
  }

  /// Clears the fault and every state.
  void reset() noexcept;

  bool faulted() const noexcept { return fault_ != ServoFault::kNone; }
  ServoFault fault() const noexcept { return fault_; }
  const ServoCompConfig& config() const noexcept { return cfg_; }
  double integral() const noexcept { return integral_; }

 private:
  double cascade(double e) noexcept;

  ServoCompConfig cfg_;
  ServoRange range_;
  std::array<Biquad, kMaxSections> sections_{};
  double integral_ = 0.0;
  double e_prev_ = 0.0;
  double last_command_ = 0.0;
  double last_error_ = 0.0;
  ServoFault fault_ = ServoFault::kNone;
};

/// The 4 Hz force filter of [HDTS] (force_filter(), section 2.2, item 10): a critically
/// damped second-order lag, H(s) = wn^2 / (s + wn)^2, with wn set so that the -3 dB point is
/// at the bandwidth (wn = w_3dB / sqrt(sqrt(2) - 1)), discretized by Tustin prewarped there.
class SecondOrderLag {
 public:
  SecondOrderLag(double bandwidth_hz, double sample_rate_hz) noexcept;
  double step(double x) noexcept { return biquad_.step(x); }
  void reset(double x = 0.0) noexcept { biquad_.set_steady_state(x, x); }
  const BiquadCoefficients& coefficients() const noexcept { return biquad_.coefficients(); }

 private:
  Biquad biquad_;
};

/// jr3_calibration() of [HDTS] (item 12): the least-squares bias and scale of a sensor
/// channel from readings at known loads, measured = scale * true + bias. Start-up code, not
/// loop code (it may take its time, never allocates either).
struct Calibration {
  double scale = 1.0;
  double bias = 0.0;
  double rms_residual = 0.0;
  bool ok = false;  ///< false when the known loads do not span (all equal)
};
Calibration calibrate(const double* known, const double* measured, int n) noexcept;

}  // namespace loopsmith::runtime
