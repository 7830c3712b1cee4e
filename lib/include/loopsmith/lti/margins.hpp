// Stability margins of a loop L, exact: every crossover is found by a certified search along
// the frequency axis of L's factored form (lti/axis_search.hpp), never read off a grid.
//
// The gain and phase margins are chosen as python-control and MATLAB choose them: of all phase
// crossovers the one with the smallest |log GM|, of all gain crossovers the one with the
// smallest |PM|; every crossing is listed too. The delay margin is the smallest added delay
// that puts a gain crossover on -1: min over crossovers of (PM mod 360 deg, in rad) / w. A loop
// with its own delay has infinitely many phase crossovers: those where |L| >= -120 dB are
// listed (GM beyond 120 dB is not one a design is judged by).
//
// Closed-loop stability two ways that must agree: the eigenvalues of the closed loop's
// state-space realization (lti/state_space.hpp), and the Nyquist criterion counted on the
// shifted axis Re lambda = -eps (every pole of L on the axis, an integrator, then lies to its
// right, so no indentation is needed; eps = 1e-9 of the smallest root modulus). A closed-loop
// pole within eps of the axis is not stable. With a continuous delay only the Nyquist count
// applies. Where the two disagree, or a figure disagrees with a plain grid of the frequency
// response (`verify`), the result says so (verified = false) instead of answering.
#pragma once

#include <complex>
#include <string>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "loopsmith/lti/polynomial.hpp"
#include "loopsmith/lti/axis_search.hpp"
#include "loopsmith/lti/transfer_function.hpp"
#include "loopsmith/lti/zpk.hpp"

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
  /// Every figure agreed with its independent check; false: `disagreement` says which did not,
  /// and no figure may be trusted.
  bool verified = true;
  std::string disagreement;
};

struct MarginsOptions {
  /// Check every figure against an independent method: a plain grid of the frequency response
  /// for the crossings and the peak sensitivity (the closed-loop eigenvalues and the Nyquist
  /// count are always compared).
  bool verify = true;
};

/// Margins of a loop in factored form, continuous or sampled (the scaled w-plane).
Margins margins(const Zpk& loop, const MarginsOptions& options = {});

/// The margins of a continuous, delay-free loop from its expanded polynomials alone (degree up to
/// 12): the crossings are the simple positive roots of |N|^2 - |D|^2 and Im(N conj D) in x = mu^2
/// (lti/real_roots.hpp), the peak sensitivity min_ratio_on_axis(D + N, D), stability Routh-Hurwitz
/// on D + N. No factored form, no eigenvalues, no grid: the fast route the Monte Carlo of
/// analysis/uncertainty.hpp takes for each sample, whose answers it checks against margins() on a
/// share of the cloud. Nullopt where this route cannot answer (a tangency, a root at 0 on both
/// sides, an improper or out-of-range loop): margins() must be used. `verified` stays true: the
/// independent checks are the caller's.
std::optional<Margins> polynomial_margins(const ExpandedLoop& loop);

/// polynomial_margins of the loops C P for many plants P from their coefficients (the Monte
/// Carlo's route): the compensator C (none: the loop is P) expanded once on a scale fixed for them
/// all, each plant's coefficients scaled, normalized and multiplied into fixed buffers, so a loop
/// costs no allocation but its Margins' crossings. The same answers as
/// polynomial_margins(series(expand(C, scale), expand(P, scale))), declining what it declines.
class SeriesMargins {
 public:
  SeriesMargins(const TransferFunction* compensator, double scale);
  /// The margins of C P with P = num / den (ascending coefficients).
  std::optional<Margins> operator()(std::span<const double> num_ascending, std::span<const double> den_ascending) const;
  /// The same into `out`, whose crossings' storage is reused (a loop of the Monte Carlo allocates
  /// nothing); false where declined (out then holds no answer).
  bool operator()(std::span<const double> num_ascending, std::span<const double> den_ascending, Margins& out) const;

 private:
  double scale_ = 1.0;
  std::vector<double> num_, den_;  // C's expansion (empty: no compensator)
  double log_ratio_ = 0.0;
  bool negative_ = false;
};

/// Closed-loop stability alone (the eigenvalues beside the Nyquist count, as in margins()).
struct StabilityVerdict {
  bool stable = false;
  bool verified = true;  ///< false: the two methods disagreed, or the count could not be made
  std::string disagreement;
};
StabilityVerdict closed_loop_stability(const Zpk& loop);

/// Margins of a continuous loop L(s) (proper).
Margins margins(const TransferFunction& loop, const MarginsOptions& options = {});

/// The loop as it runs at sample time T: the compensator discretized by Tustin, the plant
/// under a zero-order hold (its input delay_s late).
Margins sampled_margins(const TransferFunction& compensator, const TransferFunction& plant, double sample_time_s,
                        double delay_s = 0.0, const MarginsOptions& options = {});

/// min over the axis of |1 + loop| / |weight| (weight null: 1): from the expanded polynomials
/// where the degree is low and their value agrees with the factored form's, else by the
/// certified branch and bound of lti/axis_search.hpp. The drive peak is its inverse with the
/// compensator as weight.
AxisMinimum return_difference_minimum(const Zpk& loop, const Zpk* weight = nullptr);

/// The minimum over y >= 0 (and y -> infinity) of |top(jy) / bottom(jy)|, exactly: seeded by
/// the values at y = 0 and at y_candidates. First the local minimum next to the best candidate
/// (else the lowest of those next to the others), certified global: with mu just under it (by
/// 1e-9), |top|^2 - mu |bottom|^2 > 0 near it by its Taylor expansion and elsewhere by Descartes'
/// rule on intervals, sharpened by an AM-GM cover (real_roots.hpp); where that certificate is not
/// found, from the roots of |top|^2 - mu |bottom|^2 and the stationary points of the ratio. Points
/// where bottom vanishes are skipped. The peak of a gain |G| is 1 / min |1/G|: top = den,
/// bottom = num.
struct RatioMinimum {
  double value = 0.0;        ///< the minimum of |top/bottom|
  double y = 0.0;            ///< where it is (NaN if nowhere finite)
  bool at_infinity = false;  ///< the infimum is the limit y -> infinity
};
RatioMinimum min_ratio_on_axis(const Polynomial& top, const Polynomial& bottom, std::span<const double> y_candidates);

/// Whether every root of p has a negative real part (Routh-Hurwitz; roots as fallback).
bool is_hurwitz(const Polynomial& p);

}  // namespace loopsmith::lti
