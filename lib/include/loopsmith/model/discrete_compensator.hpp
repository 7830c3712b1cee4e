// A compensator of the paper's structure as the runtime runs it: the lead-lag part
//   gain prod(s/z + 1) / prod(s/p + 1)
// discretized and factored into second-order sections, and the integral path ki/s kept apart
// (it carries the anti-windup). Methods:
//   - Tustin, s = c (z - 1)/(z + 1) with c = 2/T, or c = w_p / tan(w_p T / 2) when prewarped
//     at w_p (the response is then exact at w_p); each root maps as z = (c + s)/(c - s) and
//     every excess pole brings a zero at z = -1;
//   - matched pole-zero: z = exp(sT), excess poles bring zeros at z = -1, DC gain matched;
//   - zero-order hold: the step-invariant equivalent (lti/discretize.hpp);
//   - fit: the matched map with the roots that matter at the sample rate (and the excess zeros)
//     moved to minimize the largest gain and phase error up to a fifth of the Nyquist frequency
//     (in units of 0.1 dB and 1 deg), the DC gain kept: what Tustin cannot reach for a corner
//     near the band's edge (Eq. 1's 15 rad/s pole at 120 Hz: 0.28 dB by Tustin, 0.11 dB at
//     the best prewarping).
// Roots are mapped one by one, never through expanded z-polynomials, so that a lag pole at
// 0.06 rad/s (z = 0.9995 at 120 Hz) keeps its digits.
#pragma once

#include <complex>
#include <limits>
#include <string>
#include <vector>

#include "loopsmith/model/compensator.hpp"
#include "loopsmith/lti/discrete_transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/runtime/servo_config.hpp"

namespace loopsmith::model {

enum class Discretization { kTustin, kMatched, kZoh, kFit };
const char* to_string(Discretization d);
/// "tustin", "matched", "zoh", "fit"; throws UsageError otherwise.
Discretization discretization_from_string(const std::string& s);

struct DiscretizeOptions {
  Discretization method = Discretization::kTustin;
  double prewarp_rad_s = 0.0;  ///< Tustin only; 0: none. Unit: [rad/s]
  /// Tustin only: choose the prewarping frequency that minimizes the largest gain error up to
  /// a fifth of the Nyquist frequency (prewarp_rad_s is then ignored).
  bool auto_prewarp = false;
};

struct DiscreteCompensator {
  double sample_time_s = 0.0;  ///< Unit: [s]
  Discretization method = Discretization::kTustin;
  double prewarp_rad_s = 0.0;  ///< Unit: [rad/s]
  std::vector<runtime::BiquadCoefficients> sections;  ///< the lead-lag part, in cascade
  double ki = 0.0;  ///< the integral path's gain. Unit: [counts/(rad s)]
  runtime::IntegralRule integral_rule = runtime::IntegralRule::kTrapezoidal;

  /// The whole compensator's response at z.
  std::complex<double> at_z(std::complex<double> z) const;
  /// ... at z = exp(j w T).
  std::complex<double> at(double w_rad_s) const { return at_z(std::polar(1.0, w_rad_s * sample_time_s)); }
};

/// The servo's anti-windup and command limit, as runtime::ServoComp applies them, in the
/// compensator's output unit (a gain file's counts over its counts_per_unit): on a change of
/// sign of the error the integral is multiplied by integral_sign_change_factor, then clamped at
/// +-integral_limit; the command at +-output_limit. The defaults apply none of them.
struct ServoRules {
  double integral_sign_change_factor = 1.0;
  double integral_limit = std::numeric_limits<double>::infinity();  ///< Unit: [the compensator's output]
  double output_limit = std::numeric_limits<double>::infinity();    ///< Unit: [the compensator's output]
  /// The DAC the command leaves through (a gain file's dac_bits; 0: none): whole counts of
  /// counts_per_unit a unit of the compensator's output, clipped at its range
  /// (runtime::dac_output). A simulation's; an exact orbit's map has no derivative through it.
  int dac_bits = 0;
  double counts_per_unit = 1.0;
  /// UsageError naming `what` unless the factor is in [0, 1], the limits positive, dac_bits 0
  /// or runtime::kDacBitsMin..kDacBitsMax and counts_per_unit positive.
  void validate(const std::string& what) const;
};

/// Splits a compensator into lead-lag part and integral gain: exact for the paper's form; for
/// num/den, a simple pole at s = 0 becomes the integral path (its residue), the rest the
/// lead-lag part.
void split_integral(const model::Compensator& c, lti::TransferFunction* lead_lag, double* ki);

DiscreteCompensator discretize(const model::Compensator& c, double sample_time_s, const DiscretizeOptions& options);

/// True when the compensator runs at rate_hz (its sample time 1/rate_hz to 1e-12).
bool runs_at(const DiscreteCompensator& d, double rate_hz);

/// The discrete compensator in the scaled w-plane lambda = (2/T)(z - 1)/(z + 1), factored, for
/// the figures of the loop exactly as it will run: each section's roots computed as u = z - 1
/// (the sums of a section near z = 1 recovered exactly) and mapped one by one; the trapezoidal
/// integrator is ki / lambda, the forward-Euler one ki (1 - lambda T/2) / lambda.
lti::Zpk to_w_plane(const DiscreteCompensator& d);

/// The runtime's view: sections, integral path, limits.
runtime::ServoCompConfig to_servo_config(const DiscreteCompensator& d, double output_limit_counts,
                                         double integral_limit_counts, double integral_sign_change_factor);

/// The largest |dB| and |deg| difference between the discrete and the continuous response on
/// a log grid from w_min to w_max (the check that a gain file does what its design says).
struct DiscretizationError {
  double max_gain_db = 0.0;
  double max_phase_deg = 0.0;
  /// The most the discrete gain rises above the continuous one (0 when it never does), the error
  /// that raises the drive and lowers the gain margin. To Nyquist this is the figure to read: a
  /// strictly proper compensator's Tustin form falls to 0 at Nyquist, an infinite |dB| error that
  /// costs nothing, while a pole near z = -1 peaks there. Unit: [dB]
  double max_gain_excess_db = 0.0;
  double w_max_rad_s = 0.0;  ///< the upper end checked
};
DiscretizationError discretization_error(const model::Compensator& c, const DiscreteCompensator& d, double w_min,
                                         double w_max);

}  // namespace loopsmith::model
