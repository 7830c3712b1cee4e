#include "loopsmith/lti/discrete_transfer_function.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>

namespace loopsmith::lti {

DiscreteTransferFunction::DiscreteTransferFunction(Polynomial num, Polynomial den, double T)
    : num_(std::move(num)), den_(std::move(den)), T_(T) {
  assert(!den_.is_zero() && T_ > 0.0);
}

std::complex<double> DiscreteTransferFunction::at(double w) const noexcept {
  return (*this)(std::polar(1.0, w * T_));
}

double DiscreteTransferFunction::dc_gain() const noexcept { return num_(1.0) / den_(1.0); }

WPlaneTransferFunction::WPlaneTransferFunction(Polynomial num, Polynomial den, double T)
    : num_(std::move(num)), den_(std::move(den)), T_(T) {
  assert(!den_.is_zero() && T_ > 0.0);
}

std::complex<double> WPlaneTransferFunction::at(double w) const noexcept {
  return (*this)({0.0, std::tan(0.5 * w * T_)});
}

DiscreteTransferFunction WPlaneTransferFunction::to_z() const {
  // f(v) = sum f_k v^k, v = (z-1)/(z+1): multiply through by (z+1)^n.
  const int n = std::max(num_.degree(), den_.degree());
  const Polynomial zm1{1.0, -1.0};
  const Polynomial zp1{1.0, 1.0};
  std::vector<Polynomial> pm(static_cast<std::size_t>(n) + 1), pp(static_cast<std::size_t>(n) + 1);
  pm[0] = pp[0] = Polynomial::constant(1.0);
  for (int k = 1; k <= n; ++k) {
    pm[static_cast<std::size_t>(k)] = pm[static_cast<std::size_t>(k - 1)] * zm1;
    pp[static_cast<std::size_t>(k)] = pp[static_cast<std::size_t>(k - 1)] * zp1;
  }
  auto map = [&](const Polynomial& f) {
    Polynomial r;
    for (int k = 0; k <= f.degree(); ++k)
      r += f[k] * (pm[static_cast<std::size_t>(k)] * pp[static_cast<std::size_t>(n - k)]);
    return r;
  };
  return {map(num_), map(den_), T_};
}

WPlaneTransferFunction series(const WPlaneTransferFunction& a, const WPlaneTransferFunction& b) {
  assert(a.T_ == b.T_);
  return {a.num_ * b.num_, a.den_ * b.den_, a.T_};
}

}  // namespace loopsmith::lti
