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

}  // namespace loopsmith::lti
