// Discrete-time transfer functions H(z) = num(z) / den(z) with a sample time, and their
// w-plane form.
//
// The w-plane variable is v = (z - 1) / (z + 1), the inverse of the bilinear map: the unit
// circle z = exp(j w T) maps to the imaginary axis v = j tan(w T / 2), so the margins of a
// sampled loop are the margins of a rational function of v on the imaginary axis, computed like
// the continuous ones. The w-plane keeps the digits that z-polynomials lose: an integrator
// (z = 1) is v = 0 exactly, and a slow pole z = exp(pT) ~ 0.9995 is v = tanh(pT/2) ~ -2.5e-4,
// not a difference of two numbers near 1. (Tustin's s = (2/T)(z-1)/(z+1) is s = 2v/T.)
#pragma once

#include <complex>
#include <span>
#include <vector>

#include "loopsmith/lti/polynomial.hpp"

namespace loopsmith::lti {

class DiscreteTransferFunction {
 public:
  /// num and den are polynomials in z; the sample time is in [s] and positive.
  DiscreteTransferFunction(Polynomial num, Polynomial den, double sample_time_s);

  const Polynomial& num() const noexcept { return num_; }
  const Polynomial& den() const noexcept { return den_; }
  /// Sample time. Unit: [s]
  double sample_time() const noexcept { return T_; }

  std::complex<double> operator()(std::complex<double> z) const noexcept { return num_(z) / den_(z); }
  /// H(exp(j w T)), w in [rad/s].
  std::complex<double> at(double w_rad_s) const noexcept;
  std::vector<std::complex<double>> poles() const { return den_.roots(); }
  std::vector<std::complex<double>> zeros() const { return num_.roots(); }
  /// H(1)
  double dc_gain() const noexcept;

 private:
  Polynomial num_;
  Polynomial den_;
  double T_;
};

/// H(v) = num(v) / den(v) in the w-plane variable v = (z - 1)/(z + 1).
class WPlaneTransferFunction {
 public:
  WPlaneTransferFunction(Polynomial num, Polynomial den, double sample_time_s);

  const Polynomial& num() const noexcept { return num_; }
  const Polynomial& den() const noexcept { return den_; }
  /// Sample time. Unit: [s]
  double sample_time() const noexcept { return T_; }
  std::complex<double> operator()(std::complex<double> v) const noexcept { return num_(v) / den_(v); }
  /// H at z = exp(j w T), i.e. v = j tan(w T / 2).
  std::complex<double> at(double w_rad_s) const noexcept;

  /// The same function as a polynomial ratio in z (digits near z = 1 are lost there, not here).
  DiscreteTransferFunction to_z() const;

  friend WPlaneTransferFunction series(const WPlaneTransferFunction& a, const WPlaneTransferFunction& b);

 private:
  Polynomial num_;
  Polynomial den_;
  double T_;
};

WPlaneTransferFunction series(const WPlaneTransferFunction& a, const WPlaneTransferFunction& b);

}  // namespace loopsmith::lti
