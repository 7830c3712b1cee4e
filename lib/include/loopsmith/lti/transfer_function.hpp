// Continuous-time transfer functions G(s) = num(s) / den(s).
//
// Also the paper's compensator form ([HDTS] Eq. 1, as we read it (the transcription garbles it)):
//   Gc(s) = gain * prod_i (s/z_i + 1) / prod_j (s/p_j + 1) + ki / s,
// whose Eq. 1 instance is gain 10000, zeros {0.2}, poles {0.06, 15}, ki 100 (rad/s).
#pragma once

#include <complex>
#include <span>
#include <vector>

#include "loopsmith/lti/polynomial.hpp"

namespace loopsmith::lti {

class TransferFunction {
 public:
  TransferFunction() : num_(Polynomial::constant(0.0)), den_(Polynomial::constant(1.0)) {}
  /// den must be nonzero (asserted; validate input before).
  TransferFunction(Polynomial num, Polynomial den);

  /// Gc(s) = gain prod(s/z + 1) / prod(s/p + 1) + ki/s; corner frequencies in rad/s, each
  /// nonzero (a corner of 0 has no meaning in this form).
  static TransferFunction from_compensator_form(double gain, std::span<const double> zeros_rad_s,
                                                std::span<const double> poles_rad_s, double ki);
  static TransferFunction gain(double k) { return {Polynomial::constant(k), Polynomial::constant(1.0)}; }

  const Polynomial& num() const noexcept { return num_; }
  const Polynomial& den() const noexcept { return den_; }

  std::complex<double> operator()(std::complex<double> s) const noexcept { return num_(s) / den_(s); }
  /// G(jw)
  std::complex<double> at(double w_rad_s) const noexcept { return (*this)({0.0, w_rad_s}); }
  std::vector<std::complex<double>> response(std::span<const double> w_rad_s) const;

  std::vector<std::complex<double>> poles() const { return den_.roots(); }
  std::vector<std::complex<double>> zeros() const { return num_.roots(); }

  bool is_proper() const noexcept { return num_.degree() <= den_.degree(); }
  bool is_strictly_proper() const noexcept { return num_.degree() < den_.degree(); }
  /// Number of poles at s = 0 in excess of zeros there (the system type).
  int type() const noexcept;
  /// G(0); +-inf for type >= 1, NaN for 0/0.
  double dc_gain() const noexcept;
  /// lim s->0 of s^k G(s), k = type(): the velocity gain Kv of a type-1 system, the static
  /// gain of a type-0 one.
  double static_gain() const noexcept;

  friend TransferFunction series(const TransferFunction& a, const TransferFunction& b);
  friend TransferFunction parallel(const TransferFunction& a, const TransferFunction& b);
  /// Unity negative feedback: G / (1 + G).
  friend TransferFunction feedback(const TransferFunction& g);
  /// G / (1 + G H).
  friend TransferFunction feedback(const TransferFunction& g, const TransferFunction& h);

 private:
  Polynomial num_;
  Polynomial den_;
};

TransferFunction series(const TransferFunction& a, const TransferFunction& b);
TransferFunction parallel(const TransferFunction& a, const TransferFunction& b);
TransferFunction feedback(const TransferFunction& g);
TransferFunction feedback(const TransferFunction& g, const TransferFunction& h);

/// Logarithmically spaced frequencies from w_min to w_max inclusive.
std::vector<double> log_grid(double w_min, double w_max, int points);

}  // namespace loopsmith::lti
