// Stability margins of a loop L, exact: every crossover is a root of a polynomial, not a point
// of a frequency grid.
//
// Write L = N/D and evaluate on the imaginary axis, lambda = j y (lambda = s, y = w for a
// continuous loop; lambda = v, y = tan(wT/2) in the w-plane for a sampled one). Any real
// polynomial splits there as P(jy) = E_P(x) + j y O_P(x) with x = y^2, E and O real
// polynomials. Then
//   gain crossovers  |N|^2 - |D|^2 = E_N^2 + x O_N^2 - E_D^2 - x O_D^2 = 0,
//   phase crossovers Im(N conj D) / y = O_N E_D - E_N O_D = 0   with Re(N conj D) < 0,
//   peak sensitivity stationary points of |D + N|^2 / |D|^2,
// all polynomials in x whose positive real roots (real_roots.hpp) are the crossings.
//
// The gain and phase margins are chosen as python-control and MATLAB choose them: of all phase
// crossovers the one with the smallest |log GM|, of all gain crossovers the one with the
// smallest |PM|; every crossing is listed too. The delay margin is the smallest delay that puts
// a gain crossover on -1: min over crossovers of (PM mod 360 deg, in rad) / w. Closed-loop
// stability comes from the characteristic polynomial D + N (Routh-Hurwitz, with the
// closed-loop poles as the fallback when the Routh array is ill-conditioned). An unstable
// closed loop is flagged as such; its delay margin is 0.
#pragma once

#include <complex>
#include <limits>
#include <span>
#include <vector>

#include "loopsmith/lti/discrete_transfer_function.hpp"
#include "loopsmith/lti/polynomial.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::lti {

/// A frequency where |L| = 1.
struct GainCrossing {
  double w_rad_s = 0.0;           ///< Unit: [rad/s]
  double phase_margin_deg = 0.0;  ///< 180 + arg L there, in (-180, 180]. Unit: [deg]
};

/// A frequency where L is real and negative.
struct PhaseCrossing {
  double w_rad_s = 0.0;         ///< Unit: [rad/s]
  double gain_margin_db = 0.0;  ///< -20 log10 |L| there. Unit: [dB]
};

struct Margins {
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

  /// Gain margin; +inf when L never crosses the negative real axis. Unit: [dB]
  double gain_margin_db = kInf;
  /// Frequency of the chosen phase crossover; NaN when there is none. Unit: [rad/s]
  double w_phase_crossover_rad_s = kNaN;
  /// Phase margin; +inf when |L| never crosses 1. Unit: [deg]
  double phase_margin_deg = kInf;
  /// Frequency of the chosen gain crossover; NaN when there is none. Unit: [rad/s]
  double w_gain_crossover_rad_s = kNaN;
  /// Smallest added delay that destabilizes; +inf without crossover, 0 if unstable. Unit: [s]
  double delay_margin_s = kInf;
  /// Peak sensitivity max |1/(1 + L(jw))|; +inf with a closed-loop pole on the axis. Unit: [dB]
  double ms_db = 0.0;
  /// Where the peak sensitivity is. Unit: [rad/s]
  double w_ms_rad_s = kNaN;
  /// All closed-loop poles strictly in the left half plane (inside the unit circle if sampled).
  bool closed_loop_stable = false;
  std::vector<GainCrossing> gain_crossings;    ///< increasing frequency
  std::vector<PhaseCrossing> phase_crossings;  ///< increasing frequency
};

/// Margins of a continuous loop L(s) (proper).
Margins margins(const TransferFunction& loop);

/// Margins of a sampled loop given in the w-plane (frequencies reported in rad/s, below the
/// Nyquist frequency pi/T).
Margins margins(const WPlaneTransferFunction& loop);

/// The loop as it runs at sample time T: the compensator discretized by Tustin, the plant
/// under a zero-order hold, worked in the w-plane.
Margins sampled_margins(const TransferFunction& compensator, const TransferFunction& plant,
                        double sample_time_s);

/// The minimum over y >= 0 (and y -> infinity) of |top(jy) / bottom(jy)|, exactly: seeded by
/// the values at y = 0 and at y_candidates, certified from the roots of |top|^2 - mu |bottom|^2
/// and the stationary points of the ratio. Points where bottom vanishes are skipped. The peak
/// of a gain |G| is 1 / min |1/G|: top = den, bottom = num.
struct RatioMinimum {
  double value = 0.0;        ///< the minimum of |top/bottom|
  double y = 0.0;            ///< where it is (NaN if nowhere finite)
  bool at_infinity = false;  ///< the infimum is the limit y -> infinity
};
RatioMinimum min_ratio_on_axis(const Polynomial& top, const Polynomial& bottom, std::span<const double> y_candidates);

/// Whether every root of p has a negative real part (Routh-Hurwitz; roots as fallback).
bool is_hurwitz(const Polynomial& p);

}  // namespace loopsmith::lti
