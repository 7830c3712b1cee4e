// Discrete-time transfer functions H(z) = num(z) / den(z) with a sample time: for reference
// simulations and tests. Every figure of a sampled loop is computed from its factored form in
// the scaled w-plane instead (lti/zpk.hpp), which keeps the digits z-polynomials lose near z = 1.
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

}  // namespace loopsmith::lti
