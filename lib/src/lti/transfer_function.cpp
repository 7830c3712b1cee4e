#include "loopsmith/lti/transfer_function.hpp"

#include <cassert>
#include <cmath>
#include <limits>

namespace loopsmith::lti {

TransferFunction::TransferFunction(Polynomial num, Polynomial den)
    : num_(std::move(num)), den_(std::move(den)) {
  assert(!den_.is_zero());
}

TransferFunction TransferFunction::from_compensator_form(double gain,
                                                         std::span<const double> zeros_rad_s,
                                                         std::span<const double> poles_rad_s,
                                                         double ki) {
  Polynomial num = Polynomial::constant(gain);
  Polynomial den = Polynomial::constant(1.0);
  for (double z : zeros_rad_s) num = num * Polynomial{1.0 / z, 1.0};
  for (double p : poles_rad_s) den = den * Polynomial{1.0 / p, 1.0};
  if (ki == 0.0) return {num, den};
  // gain N/D + ki/s = (s N + ki D) / (s D)
  const Polynomial s = Polynomial::monomial(1);
  return {s * num + ki * den, s * den};
}

std::vector<std::complex<double>> TransferFunction::response(std::span<const double> w) const {
  std::vector<std::complex<double>> r;
  r.reserve(w.size());
  for (double x : w) r.push_back(at(x));
  return r;
}

int TransferFunction::type() const noexcept {
  if (num_.is_zero()) return 0;
  return den_.roots_at_origin() - num_.roots_at_origin();
}

double TransferFunction::dc_gain() const noexcept {
  const double n = num_[0];
  const double d = den_[0];
  if (d == 0.0) {
    if (n == 0.0) return static_gain();
    return std::copysign(std::numeric_limits<double>::infinity(), n);
  }
  return n / d;
}

double TransferFunction::static_gain() const noexcept {
  if (num_.is_zero()) return 0.0;
  const int kn = num_.roots_at_origin();
  const int kd = den_.roots_at_origin();
  const double n = num_[kn];
  const double d = den_[kd];
  if (kn > kd) return 0.0;
  return n / d;
}

TransferFunction series(const TransferFunction& a, const TransferFunction& b) {
  return {a.num_ * b.num_, a.den_ * b.den_};
}

TransferFunction parallel(const TransferFunction& a, const TransferFunction& b) {
  return {a.num_ * b.den_ + b.num_ * a.den_, a.den_ * b.den_};
}

TransferFunction feedback(const TransferFunction& g) { return {g.num_, g.den_ + g.num_}; }

TransferFunction feedback(const TransferFunction& g, const TransferFunction& h) {
  return {g.num_ * h.den_, g.den_ * h.den_ + g.num_ * h.num_};
}

std::vector<double> log_grid(double w_min, double w_max, int points) {
  assert(points >= 2 && w_min > 0.0 && w_max > w_min);
  std::vector<double> w(static_cast<std::size_t>(points));
  const double l0 = std::log10(w_min);
  const double step = (std::log10(w_max) - l0) / (points - 1);
  for (int i = 0; i < points; ++i) w[static_cast<std::size_t>(i)] = std::pow(10.0, l0 + step * i);
  w.back() = w_max;
  return w;
}

}  // namespace loopsmith::lti
