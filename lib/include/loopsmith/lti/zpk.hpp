// A loop in factored form, the representation every frequency-domain figure is computed from:
//   L(lambda) = k prod_i (lambda - z_i) / prod_j (lambda - p_j) exp(-lambda tau).
// For a continuous loop lambda = s and the frequency axis is lambda = j w. For a loop sampled at
// T, lambda is the scaled w-plane variable (2/T)(z - 1)/(z + 1): the unit circle z = exp(j w T)
// is its imaginary axis lambda = j (2/T) tan(wT/2), Tustin's map is lambda = s itself, and as T
// goes to 0 the sampled loop's roots go to the continuous ones (so its figures converge to the
// continuous loop's, which z-polynomials lose at high rates: their roots crowd at z = 1). A
// sampled loop's delays are part of its rational function (tau is continuous only).
//
// Why factored: a frequency response evaluated factor by factor keeps its relative accuracy at
// any degree and any scale (a plant's coefficients times 1e-200, resonances from 1 to 10^4
// rad/s), where expanded polynomials of degree 20 lose every digit near a lightly damped mode.
// The gain is kept as its logarithm for the same reason.
//
// AxisLoop evaluates L on the imaginary axis in Bode form,
//   L(jy) = K (jy)^nu prod (1 - jy/z) / prod (1 - jy/p) exp(-j y tau),
// K the low-frequency gain, nu the net number of roots at the origin, each factor's angle 0 at
// y = 0 and continuous in y (so that the phase is the textbook one: -90 deg per net integrator,
// -180 more for a negative K), with derivatives and with enclosures of each function over an
// interval of y: what the certified crossing searches (lti/axis_search.hpp) are built on.
#pragma once

#include <complex>
#include <limits>
#include <span>
#include <utility>
#include <vector>

#include "loopsmith/lti/polynomial.hpp"
#include "loopsmith/lti/transfer_function.hpp"

namespace loopsmith::lti {

struct Zpk {
  std::vector<std::complex<double>> zeros;  ///< conjugate-closed
  std::vector<std::complex<double>> poles;  ///< conjugate-closed
  double log_gain = 0.0;                    ///< ln|k|; -inf for L = 0
  bool negative = false;                    ///< k < 0
  double delay_s = 0.0;                     ///< continuous loops only. Unit: [s]
  double sample_time_s = 0.0;               ///< 0: continuous; else the scaled w-plane. Unit: [s]

  bool sampled() const noexcept { return sample_time_s > 0.0; }
  bool is_zero() const noexcept { return log_gain == -std::numeric_limits<double>::infinity(); }
  /// max(#zeros, #poles)
  int degree() const noexcept { return static_cast<int>(std::max(zeros.size(), poles.size())); }
  /// The axis coordinate y (lambda = j y) of frequency w, and back. Unit: [rad/s]
  double y_of(double w_rad_s) const noexcept;
  double w_of(double y) const noexcept;
  /// The end of the frequency axis: infinity, or Nyquist pi/T.
  double w_end() const noexcept;
  /// L at lambda (an overflow of a loop of extreme scale gives inf).
  std::complex<double> operator()(std::complex<double> lambda) const noexcept;
  /// L at frequency w. Unit: [rad/s]
  std::complex<double> at(double w_rad_s) const noexcept { return (*this)({0.0, y_of(w_rad_s)}); }
};

/// The factored form of a continuous transfer function (roots of num and den).
Zpk zpk(const TransferFunction& g);
/// A constant gain k (of either axis).
Zpk zpk_gain(double k, double sample_time_s = 0.0);
Zpk series(const Zpk& a, const Zpk& b);
/// A continuous compensator under Tustin's map at T, prewarped at prewarp_rad_s (0: none): in
/// the scaled w-plane lambda = (2 / (c T)) s with c = 2/T unprewarped, c = w_p / tan(w_p T/2)
/// prewarped, so each root is scaled by 2 / (c T) (1 unprewarped).
Zpk tustin(const Zpk& continuous, double sample_time_s, double prewarp_rad_s = 0.0);
/// Expanded polynomials (descending powers of lambda) with L = scale^(#z - #p) k N(lambda/scale) /
/// D(lambda/scale)... : num and den of L as polynomials in mu = lambda / scale, with
/// L(lambda) = ratio * num(mu) / den(mu), ratio = exp(log_ratio) * sign. Exact up to rounding;
/// for low degrees only (the polynomial route of lti/margins.hpp).
struct ExpandedLoop {
  Polynomial num, den;  ///< in mu = lambda / scale, each with leading coefficient of modulus 1
  double scale = 1.0;   ///< the variable's scale (geometric mean of the root moduli)
  double log_ratio = 0.0;
  bool negative = false;
};
ExpandedLoop expand(const Zpk& l);
/// The same in mu = lambda / scale for a given scale (two loops expanded on one variable).
ExpandedLoop expand(const Zpk& l, double scale);
/// The same from a transfer function's coefficients, without its roots (each polynomial divided by
/// its largest coefficient's modulus, which the ratio takes: coefficients of 1e+-200 stay in range).
ExpandedLoop expand(const TransferFunction& l, double scale);
/// The coefficients p_k scale^k / max_k |p_k scale^k| of p(scale mu) into out (room for as many as
/// p has), and the log of the divisor (-inf for the zero polynomial). No term over- or underflows
/// whatever the coefficients' range: each is carried as a mantissa and a power of two where the
/// plain product would leave the range of a double.
double scale_normalized(std::span<const double> ascending, double scale, std::span<double> out);
/// The product of two expansions on one scale (a compensator's and a plant's).
ExpandedLoop series(const ExpandedLoop& a, const ExpandedLoop& b);

/// L on the imaginary axis in Bode form, with derivatives and interval enclosures (see above).
class AxisLoop {
 public:
  explicit AxisLoop(const Zpk& l);

  /// ln|L(jy)|, arg L(jy) [rad] (continuous, Bode convention), and their y-derivatives.
  double log_mag(double y) const noexcept;
  double phase(double y) const noexcept;
  double dlog_mag(double y) const noexcept;
  double dphase(double y) const noexcept;
  /// L(jy) itself, from its logarithm (inf or 0 at the extremes of range).
  std::complex<double> value(double y) const noexcept;

  /// Enclosures over [y0, y1] (0 <= y0 < y1): [min, max] bounds of each function there.
  std::pair<double, double> log_mag_range(double y0, double y1) const noexcept;
  std::pair<double, double> phase_range(double y0, double y1) const noexcept;
  std::pair<double, double> dlog_mag_range(double y0, double y1) const noexcept;
  std::pair<double, double> dphase_range(double y0, double y1) const noexcept;

  /// nu: zeros at the origin minus poles there (the loop's type, negated).
  int nu() const noexcept { return nu_; }
  /// ln|K|, the Bode gain, and its sign; arg of the low-frequency asymptote, nu pi/2 (- pi).
  double log_bode_gain() const noexcept { return log_k_; }
  bool bode_gain_negative() const noexcept { return k_negative_; }
  double phase_at_zero() const noexcept { return phase0_; }
  /// #zeros - #poles (the high-frequency slope, <= 0 for a proper loop).
  int relative_degree() const noexcept { return rel_degree_; }
  /// The |y| of roots on the imaginary axis (other than 0): where L is singular or vanishes.
  const std::vector<double>& axis_singularities() const noexcept { return singular_; }
  /// The smallest and largest modulus of a nonzero root (1 when there is none).
  double min_root_modulus() const noexcept { return r_min_; }
  double max_root_modulus() const noexcept { return r_max_; }
  /// Sum of 1/|c| over the nonzero roots (bounds how far L departs from its asymptote at low y)
  /// and sum of |c| (at high y).
  double inverse_root_sum() const noexcept { return inv_sum_; }
  double root_sum() const noexcept { return sum_; }
  double delay_s() const noexcept { return tau_; }
  const Zpk& zpk() const noexcept { return l_; }

 private:
  struct Factor {
    double a, b;      // the root c = a + jb
    double abs2;      // |c|^2
    double log_abs;   // ln|c|
    double sign;      // +1 zero, -1 pole
  };
  Zpk l_;
  std::vector<Factor> f_;
  int nu_ = 0;
  int rel_degree_ = 0;
  double log_k_ = 0.0;
  bool k_negative_ = false;
  double phase0_ = 0.0;
  double tau_ = 0.0;
  double r_min_ = 1.0, r_max_ = 1.0, inv_sum_ = 0.0, sum_ = 0.0;
  std::vector<double> singular_;
};

/// The largest degree of a plant or a compensator the tools accept: every figure is tested to
/// it (tests/numerics) and a loop of two such, continuous or sampled, is analysed in well under a
/// second. The readers refuse more.
inline constexpr int kMaxDegree = 40;

/// A root on the imaginary axis to this relative tolerance is taken as on it (its real part is
/// the rounding of an exact zero: an undamped mode, an integrator).
inline constexpr double kAxisTolerance = 1e-13;

}  // namespace loopsmith::lti
